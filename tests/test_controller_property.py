"""Property: whatever the inputs (finite, NaN, inf, any magnitude), the duty is finite and within limits."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from ecuboost.controller import OUT_LEN, OUT_U, Controller

from calibrations import controller_calibration

ANY = st.floats(allow_nan=True, allow_infinity=True)
NEAR = st.floats(min_value=-50.0, max_value=9000.0)   # mostly valid values, boost and speed alike
INPUT = st.one_of(ANY, NEAR)
TICKS = st.lists(st.tuples(INPUT, INPUT, INPUT), min_size=1, max_size=60)

CALS = [
    controller_calibration(),
    controller_calibration().updated({
        "Ts": 0.001,
        "pid": {"Kp": {"N": [1000.0, 6000.0], "value": [50.0, 0.0]}, "Ki": 200.0, "Kd": 3.0, "Tf": 0.0,
                "beta_d": 1.0, "u_lo": 12.5, "u_hi": 87.5},
        "gain_schedule": {"e1": 0.0, "e2": 0.5, "kp_beta": 20.0},
        "feedforward": {"duty": [[12.5, 20.0, 40.0, 60.0, 87.5]] * 5},
        "protection": {"failsafe_duty": 12.5, "y_valid_kPa": [-1e300, 1e300],
                       "r_valid_kPa": [-1e300, 1e300], "N_valid_rpm": [-1e300, 1e300]},
    }),
]


@settings(max_examples=150, deadline=None)
@given(TICKS, st.sampled_from(range(len(CALS))))
def test_duty_is_finite_and_within_limits_for_any_inputs(ticks, which):
    cal = CALS[which]
    ctl = Controller(cal)
    for r, y, N in ticks:
        u = ctl.step(r, y, N)
        assert math.isfinite(u)
        assert cal.u_lo <= u <= cal.u_hi
        assert u == ctl.out[OUT_U]
        assert np.all(np.isfinite(ctl.state))
        assert np.all(np.isfinite(ctl.out[:OUT_LEN]))


def axis(lo, hi, max_size=6):
    """Strategy: a strictly increasing list of floats in [lo, hi]."""
    return st.lists(st.floats(lo, hi), min_size=1, max_size=max_size, unique=True).map(sorted).filter(
        lambda a: all(b - a_ > 1e-6 for a_, b in zip(a, a[1:])))


def gain(hi):
    """Strategy: a gain in [0, hi], scalar or a table over N (rpm)."""
    table = axis(500.0, 8000.0).flatmap(
        lambda n: st.lists(st.floats(0.0, hi), min_size=len(n), max_size=len(n)).map(
            lambda v: {"N": n, "value": v}))
    return st.one_of(st.floats(0.0, hi), table)


@st.composite
def calibrations(draw):
    """Strategy: any valid calibration (other ticks, limits, gains, tables, ranges)."""
    u_lo = draw(st.floats(0.0, 50.0))
    u_hi = u_lo + draw(st.floats(0.5, 100.0 - u_lo))
    e1 = draw(st.floats(0.0, 50.0))
    p_ref, N = draw(axis(50.0, 400.0)), draw(axis(0.0, 9000.0))
    duty = draw(st.lists(st.lists(st.floats(u_lo, u_hi), min_size=len(p_ref), max_size=len(p_ref)),
                         min_size=len(N), max_size=len(N)))
    y_lo = draw(st.floats(-100.0, 100.0))
    return controller_calibration().updated({
        "Ts": draw(st.floats(1e-4, 0.1)),
        "pid": {"Kp": draw(gain(100.0)), "Ki": draw(gain(100.0)), "Kd": draw(gain(10.0)),
                "Tf": draw(gain(1.0)), "beta_d": draw(st.floats(0.0, 1.0)), "u_lo": u_lo, "u_hi": u_hi},
        "gain_schedule": {"e1": e1, "e2": e1 + draw(st.floats(0.01, 50.0)), "kp_beta": draw(st.floats(0.0, 10.0))},
        "feedforward": {"p_ref": p_ref, "N": N, "duty": duty},
        "integral": {"enabled": draw(st.booleans()), "ki_beta": draw(st.floats(0.0, 300.0)),
                     "limit_rel": draw(st.floats(0.0, 2.0)), "limit_pct": draw(st.floats(0.0, 100.0))},
        "protection": {"failsafe_duty": draw(st.floats(u_lo, u_hi)), "overboost_kPa": draw(st.floats(100.0, 500.0)),
                       "overboost_hyst_kPa": draw(st.floats(0.0, 50.0)),
                       "y_valid_kPa": [y_lo, y_lo + draw(st.floats(1.0, 600.0))],
                       "r_valid_kPa": [0.0, 400.0], "N_valid_rpm": [0.0, 9000.0]},
    })


@settings(max_examples=100, deadline=None)
@given(calibrations(), TICKS)
def test_any_valid_calibration_keeps_the_duty_finite_and_within_its_limits(cal, ticks):
    ctl = Controller(cal)
    for r, y, N in ticks:
        u = ctl.step(r, y, N)
        assert cal.u_lo <= u <= cal.u_hi
        assert np.all(np.isfinite(ctl.state))
