"""Wastegate dynamics of thesis section 2.6: transport delay on actuator pressure, position dynamics eq. 2.6.

The position filter (beta*T*s + 1)/(T*s + 1)^2 is realised as two cascaded first-order lags
x1 = u/(T s + 1), x2 = x1/(T s + 1), y = beta*x1 + (1 - beta)*x2, and discretised exactly
for a zero-order-held input.
"""

import math

import numpy as np

from ecuboost.numeric.compiled import kernel


@kernel
def position_coefficients(T_s, dt_s):
    """Return (e, h) = (exp(-dt/T), dt/T) that define the exact ZOH step of eq. 2.6 at step dt_s (s)."""
    return math.exp(-dt_s / T_s), dt_s / T_s


def position_zoh(T_s, beta, dt_s):
    """Exact ZOH discretisation of eq. 2.6 at step dt_s (s): returns (phi 2x2, gamma 2, c 2), y = c . x."""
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
    """Advance the eq. 2.6 state x[i], x[i+1] (%) one step with input u (%); e = exp(-dt/T), h = dt/T; returns y (%)."""
    x1 = x[i]
    x[i] = e * x1 + (1.0 - e) * u
    x[i + 1] = h * e * x1 + e * x[i + 1] + (1.0 - e - h * e) * u
    return beta * x[i] + (1.0 - beta) * x[i + 1]


@kernel
def position_step(x, e, h, beta, u):
    """Advance the eq. 2.6 state x (2 values, %) one step with input u (%); e = exp(-dt/T), h = dt/T; returns y (%)."""
    return position_step_at(x, 0, e, h, beta, u)


@kernel
def delay_length(delay_s, dt_s):
    """Number of whole steps (>= 0) that realise a transport delay of delay_s at step dt_s (s)."""
    return int(round(delay_s / dt_s))


@kernel
def delay_step_at(buffer, start, n, index, value):
    """Push value into the ring buffer buffer[start:start+n] at index; return (value from n steps ago, next index)."""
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
    """Push value into the ring buffer at index and return (value from len(buffer) steps ago, next index)."""
    return delay_step_at(buffer, 0, buffer.shape[0], index, value)


@kernel
def lag_factor(dt_s, tau_s):
    """exp(-dt/tau) of a first-order lag 1/(tau s + 1) stepped at dt_s (s); 0 when tau_s <= 0 (no lag)."""
    return math.exp(-dt_s / tau_s) if tau_s > 0.0 else 0.0


@kernel
def first_order_step(y, u, e):
    """Exact ZOH step of a first-order lag from output y with input u; e = lag_factor(dt, tau)."""
    return e * y + (1.0 - e) * u
