"""Reference-step metrics against hand-worked responses."""

import numpy as np
import pytest

from ecuboost.metrics import step_metrics


def test_first_order_step():
    # y = 130 + 30 (1 - e^{-t/0.5}) after t = 1 s: rise 10-90 % = 0.5 ln 9, settling ±5 % = 0.5 ln 20
    t = np.arange(0.0, 10.0, 0.001)
    y = 130.0 + 30.0 * (1 - np.exp(-np.maximum(t - 1.0, 0.0) / 0.5))
    m = step_metrics(t, y, 1.0, 130.0, 160.0)
    assert m.overshoot_kPa == 0.0
    assert m.rise_s == pytest.approx(0.5 * np.log(9.0), abs=2e-3)
    assert m.settling_s == pytest.approx(0.5 * np.log(20.0), abs=2e-3)
    assert m.iae_kPa_s == pytest.approx(30.0 * 0.5, rel=1e-3)
    assert not m.oscillating and abs(m.steady_error_kPa) < 30.0 * np.exp(-14.0)


def test_overshoot_of_a_down_step_and_sustained_oscillation():
    t = np.arange(0.0, 10.0, 0.01)
    y = np.where(t < 1.0, 180.0, 150.0 - 6.0 * np.exp(-(t - 1.0)) * np.sin(3 * (t - 1.0)) - 2.0 * np.sin(5 * t))
    m = step_metrics(t, y, 1.0, 180.0, 150.0)
    assert m.overshoot_kPa > 5.0  # below 150 kPa is overshoot for a down step
    assert m.oscillating and m.tail_ptp_kPa == pytest.approx(4.0, abs=0.05)
