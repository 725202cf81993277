"""Benchmark: one hour of 80 Hz data (288,000 rows) and a 10 s closed-loop pull analysed end to end; prints JSON.

The hour is a plant simulation (all submodels checkable: pressure, position, boost) with two hidden
effects; the pull is a full-throttle closed-loop pull at 20 Hz with only an ECU log's columns and a
hidden feedforward correction. Baseline measured in the same run: a plain numpy pass over the same
file (np.loadtxt read plus one linear least-squares fit of the position against the actuator pressure).
"""

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as `ecuboost analyze` does

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))  # the seeded generators live with the tests
import synthetic  # noqa: E402

from ecuboost.analysis import extend, loading, report  # noqa: E402
from ecuboost.calibration import load_calibration  # noqa: E402
from ecuboost.jsonfile import write_json  # noqa: E402
from ecuboost.measured import write_measured  # noqa: E402


TARGET_HOUR_S = 10.0
TARGET_PULL_S = 2.0


def timed_analysis(path, calibration=None):
    """Load, analyse and report ``path``: (wall s, CPU s, load wall s, report)."""
    start, cpu_start = time.perf_counter(), time.process_time()
    data = loading.load(path)
    load_s = time.perf_counter() - start
    analysis = extend.analyse(data, calibration=calibration)
    rep = report.build_report(analysis, data)
    write_json(rep, path.with_suffix(".json"))
    return time.perf_counter() - start, time.process_time() - cpu_start, load_s, rep


def main():
    """Generate the record, time (wall and CPU) the baseline and the full analysis, print JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one minute of data instead of one hour, no target")
    quick = parser.parse_args().quick
    duration_s, fs_hz = (60.0 if quick else 3600.0), 80.0
    cols, truth = synthetic.generate_plant(42, effects={"transport_delay": {"delay_s": 0.18},
                                                        "sensor_bias": {"bias": 3.0}},
                                       duration_s=duration_s, fs_hz=fs_hz)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "hour.csv"
        write_measured(path, cols)
        small = Path(tmp) / "small.csv"
        write_measured(small, {k: v[:2000] for k, v in cols.items()})
        extend.analyse(loading.load(small))  # compile outside the timing

        start, cpu_start = time.perf_counter(), time.process_time()
        table = np.loadtxt(path, delimiter=",", skiprows=1)
        header = path.read_text().split("\n", 1)[0].split(",")
        p_wg, pos = table[:, header.index("p_wg")], table[:, header.index("wg_pos")]
        np.linalg.lstsq(np.column_stack([p_wg, np.ones_like(p_wg)]), pos, rcond=None)
        baseline_s = time.perf_counter() - start
        baseline_cpu_s = time.process_time() - cpu_start

        total_s, cpu_s, load_s, rep = timed_analysis(path)
        pull_cols, pull_truth, cal = synthetic.generate_pull(7, {"feedforward_error": {"correction_pct": {
            float(N): 3.0 for N in load_calibration().ff_N}}}, duration_s=10.0, fs_hz=20.0)
        pull = Path(tmp) / "pull.csv"
        write_measured(pull, pull_cols)
        pull_s, pull_cpu_s, _, pull_rep = timed_analysis(pull, cal)
    found = {e["name"]: e["parameters"] for e in rep["effects"] if e["supported"]}
    pull_found = [e["name"] for e in pull_rep["effects"] if e["supported"]]
    meets = None if quick else total_s < TARGET_HOUR_S and pull_s < TARGET_PULL_S
    print(json.dumps({
        "rows": len(cols["t"]), "sample_rate_hz": fs_hz, "duration_s": duration_s,
        "baseline_numpy_read_fit_s": round(baseline_s, 3),
        "baseline_cpu_s": round(baseline_cpu_s, 3),
        "analysis_load_s": round(load_s, 3),
        "analysis_end_to_end_s": round(total_s, 3),
        "analysis_cpu_s": round(cpu_s, 3),
        "ratio_to_baseline": round(total_s / baseline_s, 2),
        "cpu_ratio_to_baseline": round(cpu_s / baseline_cpu_s, 2),
        "target_s": TARGET_HOUR_S, "hidden": truth, "found": found,
        "pull_10s_20Hz_s": round(pull_s, 3), "pull_cpu_s": round(pull_cpu_s, 3), "pull_target_s": TARGET_PULL_S,
        "pull_found": pull_found, "pull_validation": pull_rep["validation"],
        "meets_target": meets, "quick": quick,
    }, indent=2))
    return 0 if quick or meets else 1


if __name__ == "__main__":
    sys.exit(main())
