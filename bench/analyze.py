"""Benchmark: one hour of 80 Hz data (288,000 rows) analysed end to end; prints JSON.

The record is a plant simulation (all submodels checkable: pressure, position, boost) with two
hidden effects. Baseline measured in the same run: a plain numpy pass over the same file
(np.loadtxt read plus one linear least-squares fit of the position against the actuator pressure).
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
from ecuboost.jsonfile import write_json  # noqa: E402
from ecuboost.measured import write_measured  # noqa: E402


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

        start, cpu_start = time.perf_counter(), time.process_time()
        data = loading.load(path)
        load_s = time.perf_counter() - start
        analysis = extend.analyse(data)
        rep = report.build_report(analysis, data)
        write_json(rep, Path(tmp) / "report.json")
        total_s = time.perf_counter() - start
        cpu_s = time.process_time() - cpu_start
    found = {e["name"]: e["parameters"] for e in rep["effects"] if e["supported"]}
    print(json.dumps({
        "rows": len(data), "sample_rate_hz": fs_hz, "duration_s": duration_s,
        "baseline_numpy_read_fit_s": round(baseline_s, 3),
        "baseline_cpu_s": round(baseline_cpu_s, 3),
        "analysis_load_s": round(load_s, 3),
        "analysis_end_to_end_s": round(total_s, 3),
        "analysis_cpu_s": round(cpu_s, 3),
        "ratio_to_baseline": round(total_s / baseline_s, 2),
        "cpu_ratio_to_baseline": round(cpu_s / baseline_cpu_s, 2),
        "target_s": 60.0, "meets_target": None if quick else total_s < 60.0, "quick": quick,
        "hidden": truth, "found": found,
    }, indent=2))
    return 0 if quick or total_s < 60.0 else 1


if __name__ == "__main__":
    sys.exit(main())
