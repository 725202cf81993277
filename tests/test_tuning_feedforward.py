"""Feedforward map from steady-state duty sweeps, and the scaled feedforward step of the section 4.2 study."""

import numpy as np
import pytest

from ecuboost.calibration import Calibration
from ecuboost.errors import ExperimentRejected
from ecuboost.tuning import feedforward
from ecuboost.tuning.verify import scaled_feedforward

from calibrations import controller_calibration

DUTIES = np.arange(0.0, 101.0, 5.0)


def _sweep(lo, hi, p_min, p_max, curve=1.0):
    """Steady boost (kPa) flat below ``lo`` %, rising as a power ``curve`` to ``p_max`` at ``hi`` %, flat above."""
    x = np.clip((DUTIES - lo) / (hi - lo), 0.0, 1.0)
    return p_min + (p_max - p_min) * x ** curve


def test_inverse_of_a_linear_sweep_is_exact():
    boost = _sweep(10.0, 90.0, 100.0, 260.0)  # 2 kPa per %
    duty = feedforward.duty_for_boost(DUTIES, boost, [100.0, 130.0, 200.0, 260.0, 300.0, 80.0])
    assert duty == pytest.approx([10.0, 25.0, 60.0, 90.0, 90.0, 10.0])


def test_inverse_of_a_curved_sweep_interpolates_between_levels():
    boost = _sweep(10.0, 90.0, 100.0, 260.0, curve=2.0)
    duty = feedforward.duty_for_boost(DUTIES, boost, [140.0])[0]
    exact = 10.0 + 80.0 * np.sqrt(40.0 / 160.0)  # 50 %
    assert abs(duty - exact) < 1.0  # chord of a 5 % grid on x²


def test_non_monotone_sweep_uses_the_rising_envelope():
    boost = _sweep(10.0, 90.0, 100.0, 260.0)
    boost[10] -= 15.0  # a dip at 50 % (the plateau model's drop) must not fold the inverse
    duty = feedforward.duty_for_boost(DUTIES, boost, np.linspace(100, 260, 50))
    assert np.all(np.diff(duty) >= 0)


def test_active_region_edges():
    lo, hi = feedforward.active_region(DUTIES, _sweep(20.0, 70.0, 110.0, 210.0))
    assert lo == pytest.approx(20.0 + 0.03 * 50.0) and hi == pytest.approx(70.0 - 0.03 * 50.0)


def test_flat_sweep_is_rejected_with_the_speed():
    with pytest.raises(ExperimentRejected, match="2000 rpm: boost does not rise"):
        feedforward.active_region(DUTIES, np.full(len(DUTIES), 105.0), 2000.0)


def test_build_map_rows_per_speed_on_a_common_axis():
    sweeps = [_sweep(10.0, 90.0, 100.0, 180.0), _sweep(20.0, 80.0, 120.0, 240.0)]
    p_ref, N, duty = feedforward.build_map([2000.0, 4000.0], [DUTIES, DUTIES], sweeps, step_kPa=20.0)
    assert list(p_ref) == [100.0, 120.0, 140.0, 160.0, 180.0, 200.0, 220.0, 240.0]
    assert list(N) == [2000.0, 4000.0]
    assert duty[0] == pytest.approx([10.0, 30.0, 50.0, 70.0, 90.0, 90.0, 90.0, 90.0])
    assert duty[1] == pytest.approx([20.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0])


def test_scaled_feedforward_scales_the_step_from_r0():
    cal = controller_calibration().to_dict()
    scaled = scaled_feedforward(cal, 130.0, -0.2)
    Calibration.from_dict(scaled, "scaled")
    for row, new in zip(cal["feedforward"]["duty"], scaled["feedforward"]["duty"]):
        base = np.interp(130.0, cal["feedforward"]["p_ref"], row)
        expected = np.clip(base + 0.8 * (np.array(row) - base), 0.0, 100.0)
        assert new == pytest.approx(expected)
    assert scaled_feedforward(cal, 130.0, 0.0)["feedforward"] == cal["feedforward"]
