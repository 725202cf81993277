"""The tick reproduces, bit for bit, the outputs recorded from the tick before the schedule and adaptation changes."""

import numpy as np
import pytest

from tick_reference import FIXTURE, VARIANTS, inputs, record

from calibrations import controller_calibration

RECORDED = np.load(FIXTURE)


def test_the_recorded_inputs_are_the_generators():
    r, y, N = inputs()
    for name, column in (("r", r), ("y", y), ("N", N)):
        assert np.array_equal(RECORDED[name], column, equal_nan=True)


@pytest.mark.parametrize("variant", sorted(VARIANTS))
@pytest.mark.parametrize("extra", [{}, "explicit_defaults"], ids=["as_recorded", "new_keys_at_their_defaults"])
def test_outputs_and_final_state_are_identical(variant, extra):
    cal = controller_calibration().updated(VARIANTS[variant])
    if extra:   # the keys added since, given explicitly: kp_beta_neg = kp_beta, adaptation and integral off (others any)
        cal = cal.updated({"gain_schedule": {"kp_beta_neg": cal.kp_beta},
                           "feedforward_adaptation": {"enabled": False, "rate_per_s": 5.0, "band_kPa": 50.0,
                                                      "limit_pct": 30.0, "settle_s": 2.0},
                           "integral": {"enabled": False, "ki_beta": 4.0, "lead_s": 0.3, "limit_pct": 3.0}})
    outs, state = record(cal)
    expected_out, expected_state = RECORDED[variant + "_out"], RECORDED[variant + "_state"]
    width = expected_out.shape[1]
    assert np.array_equal(outs[:, :width], expected_out), np.argwhere(outs[:, :width] != expected_out)[:5]
    assert np.array_equal(state[:expected_state.size], expected_state)
