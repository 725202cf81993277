"""Analysis submodels over records, checked against scipy and hand-worked values."""

import numpy as np
from scipy.signal import cont2discrete, lfilter, lfilter_zi

from ecuboost.analysis import series
from ecuboost.numeric import SHAPES


def test_lead_lag_matches_scipy_zoh_discretisation():
    dt, T, beta = 1 / 80, 0.07, 2.5
    x = np.r_[np.full(50, 10.0), np.full(200, 60.0), np.linspace(60, 20, 300)]
    y = series.lead_lag(x, dt, np.full(x.size, T), np.full(x.size, beta))
    b, a, _ = cont2discrete(([beta * T, 1.0], [T * T, 2 * T, 1.0]), dt, method="zoh")
    b = np.ravel(b)
    expected, _ = lfilter(b, a, x, zi=lfilter_zi(b, a) * x[0])
    np.testing.assert_allclose(y, expected, atol=1e-9)
    assert y.max() > 60.0  # beta > 1 overshoots


def test_play_operator_hand_worked():
    u = np.array([50.0, 52.0, 56.0, 54.0, 50.0, 47.0])
    # width 4: output moves only once input is more than 2 away from the held value
    np.testing.assert_allclose(series.play(u, 4.0), [50.0, 50.0, 54.0, 54.0, 52.0, 49.0])


def test_delayed_shifts_by_fractional_samples():
    t = np.arange(10) * 0.1
    x = t * 10.0
    np.testing.assert_allclose(series.delayed(t, x, 0.15)[3:], x[3:] - 1.5)
    assert series.delayed(t, x, 0.15)[0] == 0.0


def test_pressure_series_quadratic_meets_the_three_conditions():
    u_min, u_max, alpha = 12.5, 94.5, 0.25
    u = np.array([0.0, u_min, 0.5 * (u_min + u_max), u_max, 100.0])
    p_ac, p_bc = np.full(5, 200.0), np.full(5, 100.0)
    p = series.pressure_series(SHAPES["quadratic"], u, p_ac, p_bc, u_min, u_max, alpha, 0.0)
    np.testing.assert_allclose(p, [200.0, 200.0, alpha * 200 + (1 - alpha) * 100, 100.0, 100.0], atol=1e-9)


def test_static_position_saturates_and_scales_with_ratio():
    N = np.full(3, 4000.0)
    p = np.array([100.0, 150.0, 400.0])
    pos = series.static_position(p, N, np.array([4000.0]), np.array([0.8829]), np.array([112.5]),
                                np.full(3, 1.2), np.zeros(3))
    np.testing.assert_allclose(pos, [0.0, 1.2 * 0.8829 * 37.5, 100.0])
