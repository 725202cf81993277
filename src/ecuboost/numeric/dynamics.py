"""Transport delay and position dynamics eq. 2.6 (thesis 2.6), exact ZOH.

(beta T s + 1)/(T s + 1)^2 = two lags x1, x2; y = beta x1 + (1 - beta) x2.
"""

import math

import numpy as np

from ecuboost.numeric.compiled import kernel


@kernel
def position_coefficients(T_s, dt_s):
    """(exp(-dt/T), dt/T) of eq. 2.6 at dt_s (s)."""
    return math.exp(-dt_s / T_s), dt_s / T_s


def position_zoh(T_s, beta, dt_s):
    """Eq. 2.6 at dt_s (s): (phi, gamma, c), y = c . x."""
    e, h = position_coefficients(T_s, dt_s)
    phi = np.empty((2, 2))
    phi[0, 0] = e
    phi[0, 1] = 0.0
    phi[1, 0] = h * e
    phi[1, 1] = e
    gamma = np.empty(2)
    gamma[0] = 1.0 - e
    gamma[1] = 1.0 - e - h * e
    c = np.empty(2)
    c[0] = beta
    c[1] = 1.0 - beta
    return phi, gamma, c


@kernel
def position_step_at(x, i, e, h, beta, u):
    """Eq. 2.6 step of x[i], x[i+1] (%) by u (%); y (%)."""
    x1 = x[i]
    x[i] = e * x1 + (1.0 - e) * u
    x[i + 1] = h * e * x1 + e * x[i + 1] + (1.0 - e - h * e) * u
    return beta * x[i] + (1.0 - beta) * x[i + 1]


@kernel
def position_step(x, e, h, beta, u):
    """Eq. 2.6 step of x (%) by u (%); y (%)."""
    return position_step_at(x, 0, e, h, beta, u)


@kernel
def delay_length(delay_s, dt_s):
    """Whole steps (>= 0) of a delay_s transport delay at dt_s (s)."""
    return int(round(delay_s / dt_s))


@kernel
def delay_step_at(buffer, start, n, index, value):
    """Push value into ring buffer[start:start+n] at index: (value n steps ago, next index)."""
    if n == 0:
        return value, 0
    out = buffer[start + index]
    buffer[start + index] = value
    index += 1
    if index == n:
        index = 0
    return out, index


@kernel
def delay_step(buffer, index, value):
    """Push value into the ring buffer at index: (value len(buffer) steps ago, next index)."""
    return delay_step_at(buffer, 0, buffer.shape[0], index, value)


@kernel
def lag_factor(dt_s, tau_s):
    """exp(-dt/tau) at dt_s (s); 0 for tau_s <= 0."""
    return math.exp(-dt_s / tau_s) if tau_s > 0.0 else 0.0


@kernel
def first_order_step(y, u, e):
    """ZOH first-order lag step from y toward input u; e = lag_factor."""
    return e * y + (1.0 - e) * u
