"""Bad input and overboost: calibrated fail-safe duty, fault bits, untouched memory, bumpless resume."""

import math

import numpy as np
import pytest

from ecuboost.controller import (
    FAULT_N_NONFINITE, FAULT_N_RANGE, FAULT_NUMERIC, FAULT_OVERBOOST, FAULT_R_NONFINITE, FAULT_R_RANGE,
    FAULT_Y_NONFINITE, FAULT_Y_RANGE, OUT_D, OUT_FAULT, OUT_I, OUT_P, OUT_U, Controller,
)
from ecuboost.controller.layout import S_D, S_ED_PREV, S_I

from calibrations import controller_calibration

TS, KP, KI, KD, TF, FF, FAILSAFE = 0.01, 2.0, 5.0, 0.1, 0.04, 30.0, 7.5


def make(changes=None):
    """Return a controller on a flat 30 % feedforward with fail-safe duty 7.5 % and the fixture's ranges."""
    cal = controller_calibration().updated({
        "Ts": TS,
        "pid": {"Kp": KP, "Ki": KI, "Kd": KD, "Tf": TF},
        "gain_schedule": {"kp_beta": 1.0},
        "feedforward": {"duty": [[FF] * 5] * 5},
        "protection": {"failsafe_duty": FAILSAFE, "overboost_kPa": 250.0, "overboost_hyst_kPa": 10.0,
                       "y_valid_kPa": [20.0, 400.0], "r_valid_kPa": [80.0, 300.0],
                       "N_valid_rpm": [500.0, 8000.0]},
    }).updated(changes or {})
    return Controller(cal)


def memory(ctl):
    """Return the PID memory (integral, filtered derivative, previous derivative input)."""
    return ctl.state[[S_I, S_D, S_ED_PREV]].copy()


BAD = [
    ((math.nan, 150.0, 3000.0), FAULT_R_NONFINITE),
    ((math.inf, 150.0, 3000.0), FAULT_R_NONFINITE),
    ((79.0, 150.0, 3000.0), FAULT_R_RANGE),
    ((300.5, 150.0, 3000.0), FAULT_R_RANGE),
    ((150.0, math.nan, 3000.0), FAULT_Y_NONFINITE),
    ((150.0, -math.inf, 3000.0), FAULT_Y_NONFINITE),
    ((150.0, 19.9, 3000.0), FAULT_Y_RANGE),
    ((150.0, 1e300, 3000.0), FAULT_Y_RANGE),
    ((150.0, 150.0, math.nan), FAULT_N_NONFINITE),
    ((150.0, 150.0, 400.0), FAULT_N_RANGE),
    ((150.0, 150.0, 9000.0), FAULT_N_RANGE),
    ((math.nan, math.inf, -1.0), FAULT_R_NONFINITE | FAULT_Y_NONFINITE | FAULT_N_RANGE),
]


@pytest.mark.parametrize(("inputs", "bits"), BAD)
def test_bad_input_gives_failsafe_flags_and_keeps_memory(inputs, bits):
    ctl = make()
    for y in (140.0, 143.0, 145.0):
        ctl.step(150.0, y, 3000.0)
    before = memory(ctl)
    for _ in range(5):
        assert ctl.step(*inputs) == FAILSAFE
        assert int(ctl.out[OUT_FAULT]) == bits
    np.testing.assert_array_equal(memory(ctl), before)
    assert ctl.out[OUT_I] == before[0]


@pytest.mark.parametrize(("r", "y", "N"), [(80.0, 150.0, 3000.0), (300.0, 150.0, 3000.0), (150.0, 20.0, 3000.0),
                                           (150.0, 240.0, 500.0), (150.0, 150.0, 8000.0)])
def test_range_edges_are_valid(r, y, N):
    ctl = make()
    ctl.step(r, y, N)
    assert ctl.out[OUT_FAULT] == 0.0


def test_resume_after_fault_is_bumpless():
    ctl = make()
    ctl.step(150.0, 140.0, 3000.0)
    ctl.step(150.0, 142.0, 3000.0)           # I = 0.9 %, d = -40 kPa/s (see the hand-worked terms test)
    for _ in range(3):
        ctl.step(150.0, math.nan, 3000.0)
    # First valid tick after the fault: y jumped to 146 meanwhile; the derivative must not see that
    # jump, only decay: d = Tf/(Tf+Ts) * (-40). The integral continues from 0.9 %.
    u = ctl.step(150.0, 146.0, 3000.0)
    d = KD * TF / (TF + TS) * -40.0
    i = 0.9 + KI * TS * 4.0
    assert (ctl.out[OUT_P], ctl.out[OUT_I], ctl.out[OUT_D]) == pytest.approx((KP * 4.0, i, d), rel=1e-12)
    assert u == pytest.approx(FF + KP * 4.0 + i + d, rel=1e-12)
    assert ctl.out[OUT_FAULT] == 0.0
    # The tick after that uses the new previous measurement again.
    ctl.step(150.0, 147.0, 3000.0)
    assert ctl.out[OUT_D] == pytest.approx(KD * (TF * (d / KD) - 1.0) / (TF + TS), rel=1e-12)


def test_overboost_forces_failsafe_until_below_ceiling_minus_hysteresis():
    ctl = make()
    sequence = [
        (245.0, 0), (250.0, 0),                  # at the ceiling: not yet overboost
        (250.5, FAULT_OVERBOOST), (245.0, FAULT_OVERBOOST), (240.0, FAULT_OVERBOOST),  # hysteresis holds
        (239.9, 0), (245.0, 0),                  # released below 240, no re-trigger up to the ceiling
        (260.0, FAULT_OVERBOOST), (230.0, 0),
    ]
    for y, bits in sequence:
        u = ctl.step(250.0, y, 3000.0)
        assert int(ctl.out[OUT_FAULT]) == bits, y
        assert (u == FAILSAFE) == bool(bits), y


def test_overboost_latch_is_held_while_the_measurement_is_invalid():
    ctl = make()
    ctl.step(200.0, 255.0, 3000.0)
    ctl.step(200.0, math.nan, 3000.0)
    assert int(ctl.out[OUT_FAULT]) == FAULT_Y_NONFINITE | FAULT_OVERBOOST
    ctl.step(200.0, 245.0, 3000.0)
    assert int(ctl.out[OUT_FAULT]) == FAULT_OVERBOOST
    ctl.step(200.0, 200.0, 3000.0)
    assert ctl.out[OUT_FAULT] == 0.0


def test_overflowing_sum_falls_back_and_keeps_memory():
    ctl = make({"pid": {"Kp": 1e308, "Kd": 1e308, "Tf": 0.0}})
    ctl.step(150.0, 150.0, 3000.0)
    before = memory(ctl)
    # P = 1e308*20 kPa and D = 1e308*2000 kPa/s overflow to +inf.
    u = ctl.step(150.0, 130.0, 3000.0)
    assert u == FAILSAFE
    assert int(ctl.out[OUT_FAULT]) == FAULT_NUMERIC
    np.testing.assert_array_equal(memory(ctl), before)
    assert math.isfinite(ctl.out[OUT_U])
