"""Property: whatever the inputs (finite, NaN, inf, any magnitude), the duty is finite and within limits."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from ecuboost.calibration import load_calibration
from ecuboost.controller import OUT_LEN, OUT_U, Controller

ANY = st.floats(allow_nan=True, allow_infinity=True)
NEAR = st.floats(min_value=-50.0, max_value=9000.0)   # mostly valid values, boost and speed alike
INPUT = st.one_of(ANY, NEAR)
TICKS = st.lists(st.tuples(INPUT, INPUT, INPUT), min_size=1, max_size=60)

CALS = [
    load_calibration(),
    load_calibration().updated({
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
