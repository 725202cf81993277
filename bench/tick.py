"""Benchmark of the controller tick; prints JSON with ratios to baselines measured in the same run.

(a) ns per tick inside a compiled loop of 10^6 ticks, against the same tick in C (bench/tick.c,
    compiled here with gcc -O2); (b) ns per tick called from Python one tick at a time, as a bus
    loop pays it, against (c) simple-pid's PID with the same gains on the same inputs. (a) and (b)
    run with the shipped calibration's feedforward adaptation off, on ("adaptation_on"), and with the
    banded integrator instead of [integral] ("banded_integrator"); the duties and final states of the
    compiled and the C tick are compared in each.
Run: python bench/tick.py [--ticks N]
"""

import argparse
import ctypes
import json
import math
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numba
import numpy as np
from simple_pid import PID

from ecuboost.calibration import load_calibration
from ecuboost.controller import S_LEARNED, Controller, layout, new_outputs, new_state, pack, tick

C_SOURCE = Path(__file__).with_name("tick.c")
PYTHON_TICKS = 200_000
A_OVER_C_MAX = 1.1
REPEATS = 7


def inputs(n, Ts):
    """Return reference, boost (kPa) and speed (rpm) arrays of n ticks: steps, a lagging boost, a speed ramp."""
    rng = np.random.default_rng(0)
    t = np.arange(n) * Ts
    r = 130.0 + 40.0 * (np.floor(t / 2.0) % 2)
    y = r + 8.0 * np.sin(2 * np.pi * 0.7 * t) + rng.normal(0.0, 1.0, n)
    N = 1500.0 + 4500.0 * (0.5 + 0.5 * np.sin(2 * np.pi * 0.05 * t))
    return r, y, N


@numba.njit  # not cached: numba's cache would keep a stale copy of tick after tick changes
def compiled_loop(params, state, out, r, y, N, u):
    """Run the tick over the arrays in compiled code, duty into u; return the sum of duties (%)."""
    total = 0.0
    for k in range(r.size):
        u[k] = tick(params, state, out, r[k], y[k], N[k])
        total += u[k]
    return total


def best_ns(runs, n):
    """Return the best of REPEATS timings of each run() (ns per tick of n ticks), the runs interleaved."""
    best = [math.inf] * len(runs)
    for _ in range(REPEATS):
        for j, run in enumerate(runs):
            start = time.perf_counter_ns()
            run()
            best[j] = min(best[j], (time.perf_counter_ns() - start) / n)
    return best


def build_c(workdir):
    """Compile bench/tick.c with gcc -O2 (layout indices as -D flags); return the loaded library."""
    names = [n for n in dir(layout) if n.split("_")[0] in ("P", "S", "OUT", "FAULT") and n.isupper()]
    defines = [f"-D{n}={getattr(layout, n)}" for n in names]
    lib = Path(workdir) / "tick_c.so"
    subprocess.run(["gcc", "-O2", "-shared", "-fPIC", *defines, str(C_SOURCE), "-o", str(lib), "-lm"], check=True)
    c = ctypes.CDLL(str(lib))
    c.run_loop.restype = ctypes.c_double
    c.run_loop.argtypes = [np.ctypeslib.ndpointer(np.float64, flags="C")] * 7 + [ctypes.c_long]
    return c


def adapting(cal):
    """Return ``cal`` with feedforward adaptation on, its band wide enough that the inputs learn often."""
    return cal.updated({"feedforward_adaptation": {"enabled": True, "rate_per_s": 0.5, "band_kPa": 10.0,
                                                   "limit_pct": 5.0}})


def variants(cal):
    """The calibrations timed: name → Calibration (the shipped one without adaptation, with it, and the banded
    integrator instead of [integral])."""
    plain = cal.updated({"feedforward_adaptation": {"enabled": False}})
    banded = plain.to_dict()
    banded.pop("integral", None)
    banded["pid"]["i_band_kPa"] = 8.0
    return {"off": plain, "on": adapting(cal), "band": type(cal).from_dict(banded, "banded integrator")}


def compiled_against_c(c, cal, r, y, N):
    """Time (a) and the C tick on the same inputs for ``cal``; return ns per tick and how far the two disagree."""
    params, n = pack(cal), r.size
    u_nb, u_c = np.empty(n), np.empty(n)
    s_nb, s_c = new_state(params), new_state(params)
    compiled_loop(params, new_state(params), new_outputs(), r, y, N, u_nb)

    def numba_run():
        s_nb[:] = new_state(params)
        compiled_loop(params, s_nb, new_outputs(), r, y, N, u_nb)

    def c_run():
        s_c[:] = new_state(params)
        c.run_loop(params, s_c, new_outputs(), r, y, N, u_c, n)

    ns_a, ns_c = best_ns([numba_run, c_run], n)
    return {
        "a_compiled_loop_ns_per_tick": round(ns_a, 2),
        "c_gcc_O2_ns_per_tick": round(ns_c, 2),
        "a_over_c": round(ns_a / ns_c, 3),
        "c_matches_numba_max_abs_duty_diff": float(np.max(np.abs(u_c - u_nb))),
        "c_matches_numba_max_abs_state_diff": float(np.max(np.abs(s_c - s_nb))),
        "learned_cells_nonzero": int(np.count_nonzero(s_nb[S_LEARNED:])),
    }


def python_calls(cal, r, y, N):
    """Time (b) for ``cal``: the bare tick and Controller.step called from Python one tick at a time (ns per tick)."""
    params = pack(cal)
    rl, yl, Nl = r.tolist(), y.tolist(), N.tolist()
    state, out = new_state(params), new_outputs()
    ctl = Controller(cal)

    def python_ticks():
        for k in range(len(rl)):
            tick(params, state, out, rl[k], yl[k], Nl[k])

    def controller_steps():
        for k in range(len(rl)):
            ctl.step(rl[k], yl[k], Nl[k])

    return best_ns([python_ticks, controller_steps], len(rl))


def main():
    """Measure (a) against C and (b) with adaptation off and on, and (c); print JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=1_000_000, help="ticks of the compiled loops")
    parser.add_argument("--quick", action="store_true", help="20,000 ticks: a check that the benchmark runs")
    args = parser.parse_args()
    n = 20_000 if args.quick else args.ticks
    cal = load_calibration()
    r, y, N = inputs(n, cal.Ts)
    m = min(n, PYTHON_TICKS)
    with tempfile.TemporaryDirectory() as tmp:
        c = build_c(tmp)
        loops = {name: compiled_against_c(c, variant, r, y, N) for name, variant in variants(cal).items()}
    gcc = subprocess.run(["gcc", "--version"], capture_output=True, text=True).stdout.splitlines()[0]
    calls = {name: python_calls(variant, r[:m], y[:m], N[:m]) for name, variant in variants(cal).items()}

    rl, yl = r[:m].tolist(), y[:m].tolist()
    pid = PID(cal.Kp.value[0], cal.Ki.value[0], cal.Kd.value[0], setpoint=rl[0],
              sample_time=None, output_limits=(cal.u_lo, cal.u_hi))

    def simple_pid_ticks():
        for k in range(m):
            pid.setpoint = rl[k]
            pid(yl[k], dt=cal.Ts)

    (ns_simple,) = best_ns([simple_pid_ticks], m)
    ns_b = calls["off"][0]
    report = {
        "ticks_compiled": n,
        "ticks_from_python": m,
        **loops["off"],
        "b_python_call_ns_per_tick": round(ns_b, 1),
        "b_controller_step_ns_per_tick": round(calls["off"][1], 1),
        "simple_pid_ns_per_tick": round(ns_simple, 1),
        "simple_pid_over_b": round(ns_simple / ns_b, 2),
        **{key: {**loops[name], "b_python_call_ns_per_tick": round(calls[name][0], 1),
                 "b_controller_step_ns_per_tick": round(calls[name][1], 1)}
           for name, key in (("on", "adaptation_on"), ("band", "banded_integrator"))},
        "targets": {"a_over_c_max": A_OVER_C_MAX, "b_ns_max": 1000, "simple_pid_over_b_min": 2.0},
        "targets_met": {
            "a_over_c": loops["off"]["a_over_c"] <= A_OVER_C_MAX,
            "a_over_c_adaptation_on": loops["on"]["a_over_c"] <= A_OVER_C_MAX,
            "a_over_c_banded_integrator": loops["band"]["a_over_c"] <= A_OVER_C_MAX,
            "b_ns": ns_b <= 1000,
            "b_ns_adaptation_on": calls["on"][0] <= 1000,
            "simple_pid_over_b": ns_simple / ns_b >= 2.0,
        },
        "gcc": gcc,
        "numba": numba.__version__,
    }
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    if shutil.which("gcc") is None:
        raise SystemExit("bench/tick.py needs gcc on PATH for the C baseline")
    main()
