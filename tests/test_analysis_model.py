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


def test_play_starts_at_the_edge_the_duty_came_from():
    u = np.array([50.0, 51.0, 53.0, 49.0, 47.0])
    # start +1: the duty had risen to 50, the play holds 2 below it; -1: it had fallen, 2 above
    np.testing.assert_allclose(series.play(u, 4.0, 1.0), [48.0, 49.0, 51.0, 51.0, 49.0])
    np.testing.assert_allclose(series.play(u, 4.0, -1.0), [52.0, 52.0, 52.0, 51.0, 49.0])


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


def test_pressure_series_linear_and_plateau_hand_worked():
    u_min, u_max, plateau = 10.0, 90.0, 8.0
    u = np.array([0.0, 10.0, 18.0, 50.0, 90.0, 100.0])
    p_ac, p_bc = np.full(6, 200.0), np.full(6, 100.0)
    linear = series.pressure_series(SHAPES["linear"], u, p_ac, p_bc, u_min, u_max, 0.25, plateau)
    np.testing.assert_allclose(linear, [200.0, 200.0, 190.0, 150.0, 100.0, 100.0], atol=1e-12)
    flat = series.pressure_series(SHAPES["quadratic_plateau"], u, p_ac, p_bc, u_min, u_max, 0.5, plateau)
    # held at p_ac up to u_min + plateau = 18 %, then eq 2.5 with alpha 0.5 (a straight line) from 18 to 90 %
    np.testing.assert_allclose(flat, [200.0, 200.0, 200.0, 200.0 - 100.0 * 32.0 / 72.0, 100.0, 100.0], atol=1e-9)


def test_static_position_saturates_and_scales_with_ratio():
    N = np.full(3, 4000.0)
    p = np.array([100.0, 150.0, 400.0])
    pos = series.static_position(p, N, np.array([4000.0]), np.array([0.8829]), np.array([112.5]),
                                np.full(3, 1.2), np.zeros(3))
    np.testing.assert_allclose(pos, [0.0, 1.2 * 0.8829 * 37.5, 100.0])


def test_delayed_on_a_jittered_grid_equals_numpy_interp():
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.9, 1.1, 5000)) / 80.0
    x = rng.normal(size=t.size).cumsum()
    for delay_s in (0.004, 1 / 80, 0.18, 0.5):
        np.testing.assert_array_equal(series.delayed(t, x, delay_s), np.interp(t - delay_s, t, x))


def test_first_order_lag_matches_scipy_foh_discretisation():
    x = np.r_[np.full(40, 5.0), np.full(300, 80.0), np.linspace(80.0, 10.0, 400)]
    for tau_s, dt in ((0.05, 1 / 80), (0.3, 1 / 80), (0.02, 0.2)):
        b, a, _ = cont2discrete(([1.0], [tau_s, 1.0]), dt, method="foh")
        b = np.ravel(b)
        expected, _ = lfilter(b, a, x, zi=lfilter_zi(b, a) * x[0])
        np.testing.assert_allclose(series.first_order_lag(x, dt, tau_s), expected, rtol=0, atol=1e-9)


def test_table_series_and_masked_sse_hand_worked():
    np.testing.assert_allclose(series.table_series(np.array([500.0, 1500.0, 1500.0, 2500.0, 9000.0]),
                                                   np.array([1000.0, 2000.0, 3000.0]), np.array([1.0, 3.0, 4.0])),
                               [1.0, 2.0, 2.0, 3.5, 4.0])
    y, p = np.array([1.0, 2.0, 4.0, 7.0]), np.array([0.0, 2.0, 1.0, 9.0])
    assert series.masked_sse(y, p, np.array([True, False, True, True])) == 1.0 + 9.0 + 4.0


def test_grid_search_coarse_to_fine_finds_the_grid_minimum_and_its_neighbours():
    from ecuboost.analysis.effects import grid_sse, refine_minimum

    grid = np.arange(0.0, 0.5 + 1e-9, 1 / 80)
    for best in (0.0, 0.0375, 0.18, 0.2437, 0.5):
        calls = []

        def sse(x):
            calls.append(x)
            return abs(x - best) + (x - best) ** 2

        coarse = grid_sse(sse, grid)
        full = np.array([sse(x) for x in grid])
        i = int(np.argmin(full))
        assert int(np.argmin(coarse)) == i
        assert refine_minimum(grid, coarse) == refine_minimum(grid, full)
        assert len(calls) - grid.size < grid.size / 2  # the coarse pass took well under the full grid's evaluations


def test_bootstrap_share_equals_numpy_resampling():
    from ecuboost.analysis.effects import BOOTSTRAP_RESAMPLES, bootstrap_confidence

    d = np.random.default_rng(5).normal(0.05, 1.0, 700)
    picks = np.random.default_rng(0).integers(0, d.size, size=(BOOTSTRAP_RESAMPLES, d.size))
    assert bootstrap_confidence(d) == np.mean(d[picks].mean(axis=1) > 0.0)


def test_a_feeding_pressure_has_its_sensor_offset_and_lag_taken_off():
    from scipy.signal import lsim

    from ecuboost.analysis.model import Sensor, nominal_model
    from ecuboost.analysis.sensing import feeding_pressure

    t = np.arange(0.0, 20.0, 0.0125)
    x = 180.0 + 40.0 * np.sin(2 * np.pi * 0.3 * t) + 15.0 * np.sin(2 * np.pi * 1.1 * t)  # true p_ac (kPa)
    tau_s, bias_kPa = 0.2, 3.0
    _, y, _ = lsim(([[-1.0 / tau_s]], [[1.0 / tau_s]], [[1.0]], [[0.0]]), x, t, X0=[x[0]])
    cols = {"t": t, "p_ac": y + bias_kPa}
    model = nominal_model()
    assert np.array_equal(feeding_pressure(model, "p_ac", cols), cols["p_ac"])  # nothing found: as logged
    found = model.replace(feeds={"p_ac": Sensor(bias=bias_kPa, lag_s=tau_s)})
    inner = slice(int(1.0 / 0.0125), -int(1.0 / 0.0125))
    assert np.max(np.abs(feeding_pressure(found, "p_ac", cols) - x)[inner]) < 0.05
    assert np.max(np.abs(y - x)[inner]) > 5.0  # what the lag alone would leave


def test_held_lag_matches_scipy_lfilter_of_the_zoh_discretisation():
    x = np.cumsum(np.random.default_rng(4).normal(size=3000)) + 40.0
    for dt, tau in ((0.0125, 1.5), (0.05, 0.3), (0.1, 20.0)):
        e = np.exp(-dt / tau)
        b, a = [0.0, 1.0 - e], [1.0, -e]
        expected, _ = lfilter(b, a, x, zi=lfilter_zi(b, a) * x[0])
        np.testing.assert_allclose(series.held_lag(x, dt, tau), expected, rtol=1e-13)


def test_a_jump_between_samples_is_timed_against_scipy_lsim():
    # a static step of 60 % at 0.3 of the interval after sample 40 (20 ms samples), the position through eq 2.6 by
    # scipy's lsim at 0.1 ms; the interval mean that assumes the jump halfway misses the first samples after it
    # by over 5 %, the fitted timing meets them within 0.3 %
    from scipy.signal import lsim

    dt, T, beta, j, share_old = 0.02, 0.07, 2.5, 40, 0.3
    t = np.arange(120) * dt
    fine = np.arange(0.0, t[-1] + 1e-9, 1e-4)
    step_at = t[j] + share_old * dt
    position = 10.0 + lsim(([beta * T, 1.0], [T * T, 2 * T, 1.0]), np.where(fine >= step_at, 60.0, 0.0), fine)[1]
    y = np.interp(t, fine, position)
    static = np.where(t > step_at, 70.0, 10.0)
    mid = np.append(0.5 * (static[1:] + static[:-1]), static[-1])
    halfway = series.lead_lag(mid, dt, np.full(t.size, T), np.full(t.size, beta))
    change = series.jump_timing(y - halfway, np.ones(t.size, bool), np.array([j]), np.array([60.0]), dt,
                                np.full(t.size, T), np.full(t.size, beta), 1.0, 0.0, 1.0, np.ones(t.size, bool), 1.0,
                                0.0, 200, 0.0)
    assert np.abs(y - halfway).max() > 5.0
    assert np.abs(y - halfway - change).max() < 0.3


def test_noise_gain_equals_the_variance_of_scipy_filtered_white_noise():
    # unit white noise on the static position, through the interval means and the ZOH discretisation of eq 2.6
    # (scipy), then a sensor of gain 1.3 and FOH lag 0.03 s: its variance is what noise_gain gives
    dt, T, beta, gain, lag = 1 / 80, 0.09, 2.2, 1.3, 0.03
    w = np.random.default_rng(5).normal(size=400_000)
    mid = 0.5 * (w[1:] + w[:-1])
    b, a, _ = cont2discrete(([beta * T, 1.0], [T * T, 2 * T, 1.0]), dt, method="zoh")
    e = np.exp(-dt / lag)
    r = lag / dt
    sensed = lfilter([1 - r * (1 - e), r * (1 - e) - e], [1.0, -e], gain * lfilter(np.ravel(b), a, mid))
    expected = np.var(sensed[1000:])
    got = series.noise_gain(dt, np.full(3, T), np.full(3, beta), 1.0, 0.0, 1.0, gain, lag, 200)
    np.testing.assert_allclose(got, expected, rtol=0.02)
