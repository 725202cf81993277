"""Benchmark: one hour of 80 Hz data (288,000 rows) open and closed loop, a 10 s closed-loop pull and a 10 s step
record analysed end to end, and a 10 s pull whose ECU does not hold its target; prints JSON.

The hour is a plant simulation (all submodels checkable: pressure, position, boost) with two hidden
effects; the closed-loop hour is the plant under its ECU at held references, the logged duty carrying the
controller's reaction to sensor noise (whose share of the error is simulated: docs/analysis.md); the pull is a
full-throttle closed-loop pull at 20 Hz with only an ECU log's columns and a hidden feedforward correction; the
step record is 10 s of the plant at 80 Hz with duty steps and a hidden delay (validated leave-one-step-out); the
off-target pull is 10 s at 10 Hz under an ECU whose integrator is bounded, boost several kPa below target, its
map off by a hidden correction (tests/offtarget.py).
Baseline, measured in the same run on every file: a plain numpy pass (np.loadtxt read plus a linear
least-squares trend of every column over time). The hour is also analysed as a user runs it, `ecuboost analyze
HOUR.csv --json` in a new process, imports included, beside the bare import of the command's module.
"""

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as `ecuboost analyze` does

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))  # the seeded generators live with the tests
import offtarget  # noqa: E402
import synthetic  # noqa: E402

from ecuboost.analysis import extend, loading, report  # noqa: E402
from ecuboost.calibration import load_calibration  # noqa: E402
from ecuboost.jsonfile import write_json  # noqa: E402
from ecuboost.measured import write_measured  # noqa: E402

TARGET_HOUR_S = 10.0
TARGET_PULL_S = 1.0
TARGET_STEPS_S = 2.0
OFF_TARGET_SEED = 0
"""Seed of the off-target pull."""
STEP_SEED = 5
"""Seed of the 10 s step record (its duty steps three times between holds)."""
CLOSED_LOOP_SEED = 3
"""Seed of the closed-loop hour (held references at every speed, the ECU's noisy duty logged)."""


def timed_analysis(path, calibration=None):
    """Load, analyse and report ``path``: (wall s, CPU s, load wall s, report)."""
    start, cpu_start = time.perf_counter(), time.process_time()
    data = loading.load(path)
    load_s = time.perf_counter() - start
    analysis = extend.analyse(data, calibration=calibration, for_report=True)
    rep = report.build_report(analysis, data)
    write_json(rep, path.with_suffix(".json"))
    return time.perf_counter() - start, time.process_time() - cpu_start, load_s, rep


def timed_baseline(path):
    """np.loadtxt of ``path`` and a least-squares linear trend of every column over time: (wall s, CPU s)."""
    start, cpu_start = time.perf_counter(), time.process_time()
    table = np.loadtxt(path, delimiter=",", skiprows=1)
    design = np.column_stack([table[:, 0], np.ones(table.shape[0])])
    np.linalg.lstsq(design, table[:, 1:], rcond=None)
    return time.perf_counter() - start, time.process_time() - cpu_start


def timed_child(args):
    """Run ``args`` in a new process: (wall s, CPU s of the process)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(args, check=True, capture_output=True)
    wall_s = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall_s, after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime


def measure_command(name, path):
    """``ecuboost analyze`` of ``path`` in a new process and the bare import of its module: the JSON figures."""
    import_s, import_cpu_s = timed_child([sys.executable, "-c", "import ecuboost.cli.analyze"])
    command_s, command_cpu_s = timed_child([sys.executable, "-m", "ecuboost", "analyze", str(path), "--json",
                                            str(path.with_suffix(".command.json"))])
    return {"import_s": round(import_s, 3), "import_cpu_s": round(import_cpu_s, 3),
            f"{name}_command_s": round(command_s, 3), f"{name}_command_cpu_s": round(command_cpu_s, 3)}


def measure(name, path, calibration=None):
    """Baseline and analysis of one file: the JSON figures (prefixed ``name``) and the report."""
    base_s, base_cpu_s = timed_baseline(path)
    total_s, cpu_s, load_s, rep = timed_analysis(path, calibration)
    return {f"{name}_baseline_s": round(base_s, 3), f"{name}_baseline_cpu_s": round(base_cpu_s, 3),
            f"{name}_load_s": round(load_s, 3), f"{name}_s": round(total_s, 3), f"{name}_cpu_s": round(cpu_s, 3),
            f"{name}_ratio_to_baseline": round(total_s / base_s, 2),
            f"{name}_cpu_ratio_to_baseline": round(cpu_s / base_cpu_s, 2),
            f"{name}_validation": rep["validation"],
            f"{name}_found": {e["name"]: e["parameters"] for e in rep["effects"] if e["supported"]
                              and e["name"] != "feedforward_error"} | {
                e["name"]: f"{sum(b['supported'] for b in e['parameters']['bins'])} supported bins"
                for e in rep["effects"] if e["supported"] and e["name"] == "feedforward_error"}}, rep


def main():
    """Generate the records, time (wall and CPU) the baselines and the full analyses, print JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one minute of data instead of one hour, no target")
    quick = parser.parse_args().quick
    duration_s, fs_hz = (60.0 if quick else 3600.0), 80.0
    hidden = {"transport_delay": {"delay_s": 0.18}, "sensor_bias": {"bias": 3.0}}
    cols, truth = synthetic.generate_plant(42, effects=hidden, duration_s=duration_s, fs_hz=fs_hz)
    pull_cols, _, cal = synthetic.generate_pull(7, {"feedforward_error": {"correction_pct": {
        float(N): 3.0 for N in load_calibration().ff_N}}}, duration_s=10.0, fs_hz=20.0)
    closed_cols, _, closed_cal = synthetic.generate_closed_loop(CLOSED_LOOP_SEED, {}, duration_s=duration_s,
                                                                fs_hz=fs_hz)
    off_cols, off_truth, off_cal = offtarget.generate_offtarget(OFF_TARGET_SEED, kind="limited", duration_s=10.0,
                                                                fs_hz=10.0)
    step_hidden = {"transport_delay": {"delay_s": 0.25}}
    step_cols, _ = synthetic.generate_plant(STEP_SEED, effects=step_hidden, duration_s=10.0, fs_hz=80.0)
    with tempfile.TemporaryDirectory() as tmp:
        paths = {name: Path(tmp) / f"{name}.csv" for name in ("hour", "small", "pull", "steps", "closed", "off")}
        write_measured(paths["hour"], cols)
        write_measured(paths["small"], {k: v[:2000] for k, v in cols.items()})
        write_measured(paths["pull"], pull_cols)
        write_measured(paths["steps"], step_cols)
        write_measured(paths["closed"], closed_cols)
        write_measured(paths["off"], off_cols)
        extend.analyse(loading.load(paths["small"]))  # compile outside the timing
        hour, _ = measure("hour", paths["hour"])
        pull, _ = measure("pull_10s_20Hz", paths["pull"], cal)
        off, _ = measure("pull_off_target_10s_10Hz", paths["off"], off_cal)
        steps, _ = measure("steps_10s_80Hz", paths["steps"])
        closed, _ = measure("hour_closed_loop", paths["closed"], closed_cal)
        command = measure_command("hour", paths["hour"])
    meets = None if quick else (hour["hour_s"] < TARGET_HOUR_S and pull["pull_10s_20Hz_s"] < TARGET_PULL_S
                                and off["pull_off_target_10s_10Hz_s"] < TARGET_PULL_S
                                and steps["steps_10s_80Hz_s"] < TARGET_STEPS_S)
    command_meets = None if quick else command["hour_command_s"] < TARGET_HOUR_S
    closed_meets = None if quick else closed["hour_closed_loop_s"] < TARGET_HOUR_S
    print(json.dumps({
        "rows": len(cols["t"]), "sample_rate_hz": fs_hz, "duration_s": duration_s, "hidden": truth, **hour,
        "target_s": TARGET_HOUR_S, **command, "command_meets_target": command_meets, **pull,
        "pull_target_s": TARGET_PULL_S, "off_target_hidden": off_truth, **off, "steps_hidden": step_hidden, **steps,
        "steps_target_s": TARGET_STEPS_S, **closed,
        "hour_closed_loop_meets_target": closed_meets,
        "meets_target": meets, "quick": quick,
    }, indent=2))
    return 0 if quick or meets else 1


if __name__ == "__main__":
    sys.exit(main())
