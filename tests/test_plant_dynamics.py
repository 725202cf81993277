"""Tests of the wastegate dynamics: exact ZOH of eq. 2.6 against scipy, the 0.1 s transport delay, the sensor lag."""

import math

import numpy as np
import pytest
from scipy import signal

from ecuboost.numeric import delay_length, delay_step, first_order_step, lag_factor, position_step, position_zoh


@pytest.mark.parametrize("T, beta, dt", [(0.1, 1.5, 0.001), (0.18, 2.8, 0.001), (0.05, 3.0, 0.0125), (0.3, 0.5, 0.01)])
def test_position_zoh_matches_scipy_cont2discrete(T, beta, dt):
    num, den = [beta * T, 1.0], [T * T, 2.0 * T, 1.0]
    Ad, Bd, Cd, Dd, _ = signal.cont2discrete(signal.tf2ss(num, den), dt, method="zoh")
    phi, gamma, c = position_zoh(T, beta, dt)
    u = np.sin(np.arange(400) * 0.05) + (np.arange(400) > 50)
    _, y_ref, _ = signal.dlsim((Ad, Bd, Cd, Dd, dt), u)
    _, y_mine, _ = signal.dlsim((phi, gamma.reshape(2, 1), c.reshape(1, 2), np.zeros((1, 1)), dt), u)
    np.testing.assert_allclose(y_mine, y_ref, atol=1e-9)
    # same transfer function: poles exp(-dt/T) twice, same DC gain 1
    np.testing.assert_allclose(np.linalg.eigvals(phi), [math.exp(-dt / T)] * 2, rtol=1e-9)
    assert (c @ np.linalg.solve(np.eye(2) - phi, gamma)) == pytest.approx(1.0)


def test_position_step_is_the_zoh_recursion():
    T, beta, dt = 0.12, 2.0, 0.001
    phi, gamma, c = position_zoh(T, beta, dt)
    x, x_ref = np.zeros(2), np.zeros(2)
    rng = np.random.default_rng(3)
    for u in rng.uniform(0, 100, 200):
        y = position_step(x, math.exp(-dt / T), dt / T, beta, u)
        x_ref = phi @ x_ref + gamma * u
        assert y == pytest.approx(c @ x_ref, abs=1e-9)


@pytest.mark.parametrize("beta", [1.5, 2.0, 2.8])
def test_position_step_response_overshoots_once_without_oscillating(beta):
    T, dt = 0.15, 0.001
    t, y = signal.step(signal.lti([beta * T, 1.0], [T * T, 2 * T, 1.0]), T=np.arange(0, 3, dt))
    x = np.zeros(2)
    mine = np.array([position_step(x, math.exp(-dt / T), dt / T, beta, 1.0) for _ in t])
    np.testing.assert_allclose(mine, np.interp(t + dt, t, y), atol=2e-3)
    peak = mine.max()
    # analytic overshoot of (beta T s + 1)/(T s + 1)^2: (beta - 1) exp(-beta/(beta - 1))
    assert peak - 1.0 == pytest.approx((beta - 1) * math.exp(-beta / (beta - 1)), abs=2e-3)
    turning = np.flatnonzero(np.diff(np.sign(np.diff(mine))) != 0)
    assert len(turning) == 1                       # one maximum, then monotone: no oscillation


def test_transport_delay_is_0_1_s_at_1_ms():
    n = delay_length(0.1, 0.001)
    assert n == 100
    assert delay_length(0.1, 0.0125) == 8
    assert delay_length(0.0, 0.001) == 0
    buf = np.full(n, 7.0)
    idx = 0
    seen = []
    for k in range(300):
        out, idx = delay_step(buf, idx, float(k))
        seen.append(out)
    assert seen[:100] == [7.0] * 100
    assert seen[100:] == [float(k) for k in range(200)]


def test_zero_delay_passes_through():
    out, idx = delay_step(np.zeros(0), 0, 3.5)
    assert (out, idx) == (3.5, 0)


def test_first_order_lag_step_matches_exponential():
    y, dt, tau = 0.0, 0.001, 0.05
    for _ in range(50):
        y = first_order_step(y, 1.0, lag_factor(dt, tau))
    assert y == pytest.approx(1.0 - math.exp(-0.05 / 0.05), rel=1e-12)
    assert first_order_step(3.0, 1.0, lag_factor(dt, 0.0)) == 1.0
