"""Benchmark: a 10 s closed-loop pull (10 Hz, ECU columns only) and one hour of 80 Hz duty steps fitted end to end
(`ecuboost fit`'s load, ranking, fit and held-out figures); prints JSON.

Both records come from hidden engines of the fit tests (tests/hidden_engine.py). Baselines, measured in the
same run on each record: one simulation of the plant over the record (what every residual of the fit costs),
and the black-box baseline's own fit (the per-band second-order model of ``identify``). ``--quick`` fits
two minutes in place of the hour.
"""

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as `ecuboost fit` does

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))  # the seeded generators live with the tests
import hidden_engine  # noqa: E402

from ecuboost.analysis import loading  # noqa: E402
from ecuboost.fit import drive as driving  # noqa: E402
from ecuboost.fit.baseline import Baseline  # noqa: E402
from ecuboost.fit.pipeline import fit_records  # noqa: E402
from ecuboost.measured import write_measured  # noqa: E402
from ecuboost.plant import load_plant_parameters  # noqa: E402

TARGETS_S = {"pull": 10.0, "hour": 60.0}
PULL_SEED, HOUR_SEED = 3, 2


def timed_fit(path):
    """Load and fit ``path``: (wall s, FitResult)."""
    start = time.perf_counter()
    result = fit_records(loading.load(path), load_plant_parameters())
    return time.perf_counter() - start, result


def timed_baselines(path):
    """(one plant simulation over the record s, the black-box baseline's fit s)."""
    data = loading.load(path)
    drive = driving.Drive(data, load_plant_parameters(), driving.record_segments(data), ("p_ic",))
    start = time.perf_counter()
    drive.simulate(np.zeros(len(drive.fd_step)))
    simulation_s = time.perf_counter() - start
    start = time.perf_counter()
    Baseline(data, data.valid)
    return simulation_s, time.perf_counter() - start


def case(name, path, noise_kPa):
    """The JSON entry of one record: fit time, baselines, ratios, target, held-out p_ic."""
    fit_s, result = timed_fit(path)
    simulation_s, baseline_s = timed_baselines(path)
    p_ic = result.figures["p_ic"]
    return {"fit_s": fit_s, "simulation_s": simulation_s, "baseline_fit_s": baseline_s,
            "fit_over_simulation": fit_s / simulation_s, "fit_over_baseline_fit": fit_s / baseline_s,
            "simulations": result.simulations, "target_s": TARGETS_S.get(name), "converged": result.estimate.converged,
            "heldout_rms_kPa": p_ic["fit_heldout"]["rms"], "baseline_heldout_rms_kPa": p_ic["baseline_heldout"]["rms"],
            "nominal_heldout_rms_kPa": p_ic["nominal_heldout"]["rms"], "noise_kPa": noise_kPa,
            "validation": result.scheme.name}


def main():
    """Generate the records, fit each, print the JSON report."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="two minutes in place of the hour")
    args = parser.parse_args()
    long_s = 120.0 if args.quick else 3600.0
    report = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, seed, kind, seconds, rate in (("pull", PULL_SEED, "pull", 10.0, 10.0),
                                                ("hour" if not args.quick else "two_minutes", HOUR_SEED, "steps",
                                                 long_s, 80.0)):
            cols, _, noise = hidden_engine.record(seed, kind, duration_s=seconds, fs_hz=rate)
            path = Path(tmp) / f"{name}.csv"
            write_measured(path, cols)
            report[name] = case(name, path, noise)
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
