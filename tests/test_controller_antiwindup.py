"""Anti-windup by conditional integration: after a long saturation the output recovers within a few ticks."""

import numpy as np
import pytest

from ecuboost.controller import OUT_I, OUT_SAT, Controller

from calibrations import controller_calibration

TS, KP, KI, FF = 0.01, 2.0, 5.0, 30.0


def make():
    """Return a PI controller (Kd = 0) on a flat 30 % feedforward, duty limits 0..100 %."""
    cal = controller_calibration().updated({
        "Ts": TS,
        "pid": {"Kp": KP, "Ki": KI, "Kd": 0.0, "u_lo": 0.0, "u_hi": 100.0},
        "gain_schedule": {"kp_beta": 1.0},
        "feedforward": {"duty": [[FF] * 5] * 5},
    })
    return Controller(cal)


def ticks_to_leave_saturation(ctl, r, y, limit):
    """Return the number of ticks until the output is strictly inside the limits again."""
    for k in range(1, 10_000):
        u = ctl.step(r, y, 3000.0)
        if ctl.out[OUT_SAT] == 0.0:
            assert u != limit
            return k
    raise AssertionError("never left saturation")


def naive_ticks_to_leave(e_hold, n_hold, e_back, limit):
    """Return the recovery ticks of the same PI without anti-windup (integrator summed over the hold)."""
    i = KI * TS * e_hold * n_hold
    for k in range(1, 100_000):
        i += KI * TS * e_back
        u = FF + KP * e_back + i
        if 0.0 < u < 100.0:
            return k
    raise AssertionError("naive PI never recovered")


@pytest.mark.parametrize(("r", "y_hold", "y_back", "limit", "side"), [
    (160.0, 150.0, 165.0, 100.0, 1.0),   # the plant cannot reach the reference: saturated high
    (120.0, 130.0, 116.0, 0.0, -1.0),    # boost stays above the reference: saturated low
])
def test_output_leaves_saturation_within_a_few_ticks(r, y_hold, y_back, limit, side):
    ctl = make()
    n_hold = 1000
    for _ in range(n_hold):
        ctl.step(r, y_hold, 3000.0)
    assert ctl.out[OUT_SAT] == side
    # The integrator stopped where it brought the output to the limit: one step Ki*Ts*|e| short at most.
    stop = limit - FF - KP * (r - y_hold)
    assert abs(ctl.out[OUT_I] - stop) <= KI * TS * abs(r - y_hold) + 1e-12
    fast = ticks_to_leave_saturation(ctl, r, y_back, limit)
    slow = naive_ticks_to_leave(r - y_hold, n_hold, r - y_back, limit)
    assert fast <= 3
    assert slow > 100 * fast


def test_integration_into_the_limit_is_skipped_and_out_of_it_runs():
    ctl = make()
    for _ in range(500):
        ctl.step(160.0, 150.0, 3000.0)
    i_before = ctl.out[OUT_I]
    # A larger positive error saturates the output: the step into the limit is skipped.
    ctl.step(200.0, 150.0, 3000.0)
    assert ctl.out[OUT_SAT] == 1.0
    assert ctl.out[OUT_I] == i_before
    # Held at the limit with a positive error: still no growth.
    ctl.step(160.0, 150.0, 3000.0)
    assert ctl.out[OUT_I] == i_before
    # A negative error integrates at once.
    ctl.step(160.0, 161.0, 3000.0)
    assert ctl.out[OUT_I] == pytest.approx(i_before - KI * TS * 1.0, rel=1e-12)


def test_without_saturation_the_integrator_sums_ki_ts_e():
    ctl = make()
    e = np.array([3.0, -1.0, 2.5, 0.5])
    for ek in e:
        ctl.step(150.0, 150.0 - ek, 3000.0)
    assert ctl.out[OUT_I] == pytest.approx(KI * TS * e.sum(), rel=1e-12)
