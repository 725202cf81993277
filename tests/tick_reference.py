"""Recorded tick outputs (tests/data/tick_reference.npz): the inputs, the calibration variants, the recorder.

The fixture holds every tick's outputs and the final state of the tick as it was before the
spool-assist schedule's kp_beta_neg and the feedforward adaptation existed, on the controller test
fixture with the VARIANTS below, over ``inputs()`` (steps, a lagging boost, a speed sweep across
and beyond the tables, NaN/out-of-range inputs, an overboost latch and release, saturation).
``python tests/tick_reference.py`` rewrites it with the current tick: only for an intended change
of the tick's outputs.
"""

from pathlib import Path

import numpy as np

from ecuboost.controller import Controller, OUT_LEN

from calibrations import controller_calibration

FIXTURE = Path(__file__).parent / "data" / "tick_reference.npz"

VARIANTS = {
    "fixture": {},
    "tables": {
        "pid": {"Kp": {"N": [1500.0, 3000.0, 6000.0], "value": [1.4, 1.0, 0.7]},
                "Ki": {"N": [2000.0, 5000.0], "value": [0.3, 0.8]},
                "Kd": {"N": [2000.0, 5000.0], "value": [0.02, 0.08]},
                "Tf": {"N": [2000.0, 5000.0], "value": [0.03, 0.06]},
                "beta_d": 0.5, "i_band_kPa": 6.0, "u_lo": 5.0, "u_hi": 95.0},
        "feedforward": {"p_ref": [110.0, 150.0, 200.0, 260.0], "N": [2000.0, 4000.0, 6500.0],
                        "duty": [[8.0, 40.0, 70.0, 90.0], [6.0, 30.0, 55.0, 80.0], [5.0, 22.0, 45.0, 66.0]]},
        "protection": {"failsafe_duty": 5.0},
        "gain_schedule": {"e1": 4.0, "e2": 12.0, "kp_beta": 3.0},
    },
    "schedule_below_one": {"gain_schedule": {"e1": 2.0, "e2": 8.0, "kp_beta": 0.5},
                           "protection": {"failsafe_duty": 12.0}},
}


def inputs(n=1500, Ts=0.01):
    """Return r, y (kPa) and N (rpm) over n ticks: steps, a lagging boost, speed sweep, faults, overboost."""
    k = np.arange(n)
    t = k * Ts
    r = 120.0 + 50.0 * (np.floor(t / 2.5) % 2) + 25.0 * (np.floor(t / 4.0) % 2)
    y = np.empty(n)
    level = r[0] - 10.0
    for i in range(n):
        level += 0.03 * (r[i] - level)
        y[i] = level + 3.0 * np.sin(0.37 * i) + 1.5 * np.sin(2.1 * i + 0.4)
    N = 1200.0 + 5400.0 * (0.5 - 0.5 * np.cos(2 * np.pi * t / 9.0))
    y[300:306] = np.nan
    y[420:423] = 500.0
    r[520:524] = np.inf
    N[610:615] = 200.0
    N[640] = np.nan
    y[700:760] = np.linspace(240.0, 262.0, 60)
    y[760:800] = np.linspace(262.0, 235.0, 40)
    r[900:1000] = 290.0
    y[1000:1050] = 60.0
    y[1100:1150] = 280.0
    return r, y, N


def record(cal):
    """Return the OUT_* outputs of every tick (n x OUT_LEN) and the final state for calibration ``cal``."""
    r, y, N = inputs(Ts=cal.Ts)
    ctl = Controller(cal)
    outs = np.empty((r.size, OUT_LEN))
    for i in range(r.size):
        ctl.step(float(r[i]), float(y[i]), float(N[i]))
        outs[i] = ctl.out
    return outs, ctl.state.copy()


def main():
    """Record every variant over the inputs and write FIXTURE."""
    cal = controller_calibration()
    r, y, N = inputs(Ts=cal.Ts)
    data = {"r": r, "y": y, "N": N}
    for name, change in VARIANTS.items():
        data[name + "_out"], data[name + "_state"] = record(cal.updated(change))
    np.savez_compressed(FIXTURE, **data)


if __name__ == "__main__":
    main()
