"""First checks of the compiled tick with the shipped calibration."""

import math

from ecuboost.calibration import load_calibration
from ecuboost.controller import FAULT_R_NONFINITE, OUT_FAULT, OUT_I, Controller
from ecuboost.controller.layout import S_I


def test_first_tick_at_zero_error_outputs_the_feedforward():
    cal = load_calibration()
    ctl = Controller(cal)
    # 145 kPa lies midway between the 130 and 160 kPa columns, 3000 rpm midway between 2500 and 3500.
    rows = [(0, 1), (0, 2), (1, 1), (1, 2)]
    by_hand = sum(cal.ff_duty[i + 1][j] for i, j in rows) / 4.0
    assert ctl.step(145.0, 145.0, 3000.0) == by_hand


def test_nan_reference_gives_failsafe_and_keeps_integral():
    ctl = Controller(load_calibration())
    ctl.step(150.0, 140.0, 3000.0)
    integral = ctl.out[OUT_I]
    assert ctl.step(math.nan, 140.0, 3000.0) == ctl.cal.failsafe_duty
    assert int(ctl.out[OUT_FAULT]) == FAULT_R_NONFINITE
    assert ctl.state[S_I] == integral
