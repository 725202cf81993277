"""Benchmark of the automated tune; prints JSON with ratios to baselines measured in the same run.

(a) Wall time of a full ``ecuboost tune`` at 8 speeds on the simulator, in a fresh interpreter,
    with an empty numba cache (JIT included) and again with the cache it left (targets: 15 s cold, 10 s cached,
    default studies);
    also its CPU time, which other load on the shared machine does not lengthen.
(b) A verification sweep (speeds × λ × feedforward error × plant variations) in closed-loop
    simulated seconds per wall second on warmed-up workers (best of 3): one worker (the baseline)
    against two worker processes and two Dask LocalCluster workers; the workers' start-up time is
    reported separately, and so is the speed-up two processes get on pure CPU work at the same
    time (what the shared machine gives a second worker).
Run: python bench/tune.py [--speeds 2000:5500:500]
"""

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from ecuboost.calibration import load_calibration
from ecuboost.errors import ExperimentRejected
from ecuboost.tuning import pipeline, verify
from ecuboost.tuning.experiments import SimRig
from ecuboost.tuning.sweep import LOCAL, Runner
from ecuboost.tuning.studies import SCHEDULE_OFF

TARGET_COLD_S = 15.0
TARGET_WARM_S = 10.0
REPEATS = 3
SWEEP_LAMBDAS_S = (0.7, 1.3, 2.2, 3.0)
SWEEP_FF_ERRORS = (-0.1, 0.1)
SWEEP_PLANTS = [verify.NOMINAL, "actuator delay 0.15 s", "position gain x0.8", "p_ic sensor lag 50 ms"]


def _children_cpu_s():
    """CPU seconds (user + system) used so far by this process' finished children."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def timed_tune(speeds, work, cache_dir):
    """Wall and CPU time (s) of ``ecuboost tune`` in a new interpreter with NUMBA_CACHE_DIR = ``cache_dir``."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache_dir))
    command = [sys.executable, "-m", "ecuboost", "tune", "--speeds", speeds, "--lambda", "1.3",
               "-o", str(work / "cal.toml")]
    start, cpu = time.perf_counter(), _children_cpu_s()
    subprocess.run(command, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - start, _children_cpu_s() - cpu


def sweep_cases(speeds):
    """Verification cases: every speed × SWEEP_LAMBDAS_S × SWEEP_FF_ERRORS × SWEEP_PLANTS (verify.PLANTS names)."""
    results = []
    for N in speeds:
        try:
            results.append(pipeline.tune_speed(SimRig(verify.plant_parameters()), N))
        except ExperimentRejected:
            pass  # a speed without boost authority is skipped, as ecuboost tune does
    base = load_calibration()
    cases = []
    for lam in SWEEP_LAMBDAS_S:
        cal = pipeline.calibration_dict(base, results, lam, SCHEDULE_OFF, "bench")
        for err in SWEEP_FF_ERRORS:
            cases += verify.speed_cases(results, cal, ff_error=err,
                                        plants={name: verify.PLANTS[name] for name in SWEEP_PLANTS})
    return cases


def _burn(n):
    """Pure-Python CPU work: the sum of squares below ``n``."""
    return sum(i * i for i in range(n))


def machine_speedup(tasks=8, n=2_000_000):
    """Speed-up of two processes over one on pure CPU work now: what this machine can give a 2-worker sweep."""
    start = time.perf_counter()
    for _ in range(tasks):
        _burn(n)
    one = time.perf_counter() - start
    with ProcessPoolExecutor(max_workers=2) as pool:
        list(pool.map(_burn, [n, n]))
        start = time.perf_counter()
        list(pool.map(_burn, [n] * tasks))
        two = time.perf_counter() - start
    return round(one / two, 2)


def throughput(cases, workers, scheduler=None):
    """Best of REPEATS runs of ``cases`` on warmed-up workers: wall (s), simulated s per wall s; start-up (s)."""
    start = time.perf_counter()
    walls = []
    with Runner(workers, scheduler) as runner:
        runner.map(verify.run_case, cases[:2 * max(workers, 1)])  # start workers, load the compiled code
        ready = time.perf_counter()
        for _ in range(REPEATS):
            begin = time.perf_counter()
            runner.map(verify.run_case, cases)
            walls.append(time.perf_counter() - begin)
    wall = min(walls)
    return {"wall_s": round(wall, 3), "sim_s_per_wall_s": round(sum(case.sim_s for case in cases) / wall, 1),
            "startup_s": round(ready - start, 2)}


def main():
    """Run both benchmarks and print the JSON report."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--speeds", default="2000:5500:500")
    parser.add_argument("--quick", action="store_true", help="two speeds: a check that the benchmark runs")
    args = parser.parse_args()
    if args.quick:
        args.speeds = "3500:3500:500"
    load_before = round(os.getloadavg()[0], 2)
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        cold, cold_cpu = timed_tune(args.speeds, work, work / "numba-cache")
        warm, warm_cpu = timed_tune(args.speeds, work, work / "numba-cache")
    start, stop, step = (float(v) for v in args.speeds.split(":"))
    speeds = [start + k * step for k in range(int(round((stop - start) / step)) + 1)]
    cases = sweep_cases(speeds)[:4] if args.quick else sweep_cases(speeds)
    one = throughput(cases, 1)
    two = throughput(cases, 2)
    dask_two = throughput(cases, 2, LOCAL)
    report = {
        "tune": {"speeds": len(speeds), "wall_s_cold_jit": round(cold, 2), "wall_s_cached_jit": round(warm, 2),
                 "cpu_s_cold_jit": round(cold_cpu, 2), "cpu_s_cached_jit": round(warm_cpu, 2),
                 "target_cold_s": TARGET_COLD_S, "target_cached_s": TARGET_WARM_S,
                 "cold_over_target": round(cold / TARGET_COLD_S, 3),
                 "cached_over_target": round(warm / TARGET_WARM_S, 3),
                 "cpu_cold_over_target": round(cold_cpu / TARGET_COLD_S, 3),
                 "cpu_cached_over_target": round(warm_cpu / TARGET_WARM_S, 3),
                 "load_average_1min_before": load_before},
        "sweep": {"cases": len(cases), "closed_loop_s_per_case": cases[0].sim_s,
                  "workers_1": one, "workers_2": two, "dask_local_2": dask_two,
                  "speedup_2_over_1": round(two["sim_s_per_wall_s"] / one["sim_s_per_wall_s"], 2),
                  "speedup_dask_2_over_1": round(dask_two["sim_s_per_wall_s"] / one["sim_s_per_wall_s"], 2),
                  "cpu_count": os.cpu_count(), "load_average_1min": round(os.getloadavg()[0], 2),
                  "cpu_burn_speedup_2_over_1": machine_speedup()},
    }
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
