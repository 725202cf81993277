"""Compiled actuator submodels over records (thesis ch. 2): duty -> play -> eq 2.4/2.5 -> delay -> eq 2.1 -> 2.6."""

import math

import numpy as np

from ecuboost.numeric.compiled import array_kernel, kernel
from ecuboost.numeric import actuator, dynamics
from ecuboost.numeric.tables import interp_clamped


@array_kernel
def pressure_series(shape, u_pct, p_ac_kPa, p_bc_kPa, u_min, u_max, alpha, plateau_pct):
    """p_wg (kPa) from duty (%) and feeding pressures (kPa); map shape SHAPE_*."""
    out = np.empty(u_pct.size)
    if shape == actuator.SHAPE_LINEAR:
        for i in range(u_pct.size):
            out[i] = actuator.pressure_linear(u_pct[i], p_ac_kPa[i], p_bc_kPa[i], u_min, u_max)
        return out
    # the shape is chosen once, outside the loop (a choice per sample keeps the loop from being vectorised)
    quadratic_from = u_min + plateau_pct if shape == actuator.SHAPE_PLATEAU else u_min
    for i in range(u_pct.size):
        out[i] = actuator.pressure_quadratic(u_pct[i], p_ac_kPa[i], p_bc_kPa[i], quadratic_from, u_max, alpha)
    return out


@array_kernel
def play(u_pct, width_pct, start=0.0):
    """Duty (%) through a play of width_pct (%); ``start`` +1: the duty rose to u_pct[0]."""
    out = np.empty(u_pct.size)
    held = u_pct[0] - start * 0.5 * width_pct
    for i in range(u_pct.size):
        held = actuator.hysteresis(u_pct[i], held, width_pct)
        out[i] = held
    return out


def delayed(t_s, x, delay_s):
    """x delayed by delay_s (s) on t_s (s), interpolated, held at first."""
    if delay_s <= 0.0:
        return x
    return shifted(t_s, x, float(delay_s))


@array_kernel
def shifted(t_s, x, delay_s):
    """x at t_s - delay_s (s) on increasing t_s, as np.interp, one pass."""
    out = np.empty(x.size)
    j = 0
    for i in range(x.size):
        q = t_s[i] - delay_s
        if q < t_s[0]:
            out[i] = x[0]
            continue
        while t_s[j + 1] <= q:  # q < t_s[i] <= t_s[-1]: j stays below the last index
            j += 1
        if t_s[j] == q:
            out[i] = x[j]
        else:
            out[i] = (x[j + 1] - x[j]) / (t_s[j + 1] - t_s[j]) * (q - t_s[j]) + x[j]
    return out


@array_kernel
def static_position(p_wg_kPa, N_rpm, table_N, table_k, table_p0, ratio, dp0_kPa):
    """Static wg_pos (%), eq 2.1 with Table 2.1; gain ratio, p0 offset (kPa) per sample or scalar."""
    out = np.empty(p_wg_kPa.size)
    k_N = p0_N = 0.0
    each_ratio, each_dp0 = ratio.size > 1, dp0_kPa.size > 1
    for i in range(p_wg_kPa.size):
        if i == 0 or N_rpm[i] != N_rpm[i - 1]:  # the table is looked up again only when the speed moves
            k_N = interp_clamped(N_rpm[i], table_N, table_k)
            p0_N = interp_clamped(N_rpm[i], table_N, table_p0)
        k = k_N * ratio[i if each_ratio else 0]
        out[i] = actuator.position_from_pressure(p_wg_kPa[i], k, p0_N + dp0_kPa[i if each_dp0 else 0])
    return out


@array_kernel
def table_series(x, table_x, table_y):
    """Table interpolated, clamped."""
    out = np.empty(x.size)
    for i in range(x.size):
        out[i] = out[i - 1] if i > 0 and x[i] == x[i - 1] else interp_clamped(x[i], table_x, table_y)
    return out


@array_kernel
def lead_lag(x, dt_s, T_s, beta):
    """Eq 2.6 (beta*T*s + 1)/(T*s + 1)^2, ZOH-exact at dt_s, from rest on x[0]; T_s, beta per sample."""
    out = np.empty(x.size)
    state = np.full(2, x[0])
    e = h = 0.0
    for i in range(x.size):
        if i == 0 or T_s[i] != T_s[i - 1]:  # exp only when the time constant moves
            e, h = dynamics.position_coefficients(T_s[i], dt_s)
        out[i] = beta[i] * state[0] + (1.0 - beta[i]) * state[1]
        dynamics.position_step(state, e, h, beta[i], x[i])
    return out


@array_kernel
def directional_lead_lag(x, dt_s, T_s, close_ratio, beta):
    """lead_lag with T_s opening, close_ratio * T_s closing."""
    out = np.empty(x.size)
    state = np.full(2, x[0])
    e_open = h_open = e_close = h_close = 0.0
    for i in range(x.size):
        if i == 0 or T_s[i] != T_s[i - 1]:  # exp only when the time constant moves
            e_open, h_open = dynamics.position_coefficients(T_s[i], dt_s)
            e_close, h_close = dynamics.position_coefficients(close_ratio * T_s[i], dt_s)
        out[i] = beta[i] * state[0] + (1.0 - beta[i]) * state[1]
        if x[i] >= state[0]:
            dynamics.position_step(state, e_open, h_open, beta[i], x[i])
        else:
            dynamics.position_step(state, e_close, h_close, beta[i], x[i])
    return out


@kernel
def lag_coefficients(dt_s, tau_s):
    """(e, b0, b1) of 1/(tau_s s + 1), FOH at dt_s: (b0 z + b1)/(z - e); (0, 1, 0) if tau_s <= 0."""
    if tau_s <= 0.0:
        return 0.0, 1.0, 0.0
    e = math.exp(-dt_s / tau_s)
    r = tau_s / dt_s
    return e, 1.0 - r * (1.0 - e), r * (1.0 - e) - e


@array_kernel
def first_order_lag(x, dt_s, tau_s):
    """1/(tau_s s + 1), FOH at dt_s (s), on x at rest on x[0]."""
    e, b0, b1 = lag_coefficients(dt_s, tau_s)
    out = np.empty(x.size)
    z = (1.0 - b0) * x[0]
    for i in range(x.size):
        out[i] = b0 * x[i] + z
        z = b1 * x[i] + e * out[i]
    return out


@array_kernel
def held_lag(x, dt_s, tau_s):
    """1/(tau_s s + 1) on held x, one sample behind: y[k+1] = e y[k] + (1 - e) x[k]."""
    e = math.exp(-dt_s / tau_s)
    out = np.empty(x.size)
    y = x[0]
    for i in range(x.size):
        out[i] = y
        y = (1.0 - e) * x[i] + e * y
    return out


@array_kernel
def directional_held_lag(x, dt_s, tau_s, T_s, close_ratio, closing):
    """held_lag with tau_s one way only, the fast lag (T_s, close_ratio * T_s) the other."""
    e_slow = math.exp(-dt_s / tau_s)
    out = np.empty(x.size)
    y = x[0]
    for i in range(x.size):
        out[i] = y
        falls = x[i] < y
        if falls == closing:
            e = e_slow
        else:
            e = math.exp(-dt_s / (T_s[i] * (close_ratio if falls else 1.0)))
        y = (1.0 - e) * x[i] + e * y
    return out


@array_kernel
def masked_sse(y, prediction, mask):
    """Sum of squared residuals on mask."""
    total = 0.0
    for i in range(y.size):
        if mask[i]:
            r = y[i] - prediction[i]
            total += r * r
    return total


@kernel
def pulse_response(g, q, m, dt_s, T_s, beta, slow_share, slow_T_s, gain, lag_s):
    """Fill g[:m] with wg_pos's response (%) to a unit static pulse, q[:m] as sensed (lag_s s)."""
    e, h = dynamics.position_coefficients(T_s, dt_s)
    e_slow = math.exp(-dt_s / slow_T_s)
    e_lag, b0, b1 = lag_coefficients(dt_s, lag_s)
    x1 = x2 = slow = z = 0.0
    for i in range(m):
        u = 1.0 if i == 0 else 0.0
        g[i] = (1.0 - slow_share) * (beta * x1 + (1.0 - beta) * x2) + slow_share * slow
        x1, x2 = e * x1 + (1.0 - e) * u, h * e * x1 + e * x2 + (1.0 - e - h * e) * u
        slow = (1.0 - e_slow) * u + e_slow * slow
        q[i] = b0 * gain * g[i] + z
        z = b1 * gain * g[i] + e_lag * q[i]


@kernel
def slow_time_constant(slow_T_s, T_s, direction, closes):
    """Slow T (s) of a step: slow_T_s where slow_direction (0 both, 1 closing, 2 opening) acts, else T_s."""
    return slow_T_s if direction == 0 or (direction == 1) == closes else T_s


@array_kernel
def noise_gain(dt_s, T_s, beta, close_ratio, slow_share, slow_T_s, gain, lag_s, window, slow_direction=0):
    """Per-sample variance (%^2) of sensed wg_pos per unit white noise on the static position."""
    n = T_s.size
    out = np.empty(n)
    g = np.empty(window + 1)
    q = np.empty(window + 1)
    for i in range(n):
        if i > 0 and T_s[i] == T_s[i - 1] and beta[i] == beta[i - 1]:
            out[i] = out[i - 1]
            continue
        total = 0.0
        for closes in (False, True):
            T = T_s[i] * (close_ratio if closes else 1.0)
            pulse_response(g, q, window + 1, dt_s, T, beta[i], slow_share,
                           slow_time_constant(slow_T_s, T, slow_direction, closes), gain, lag_s)
            for k in range(window):
                c = 0.5 * (q[k] + q[k + 1])
                total += c * c
        out[i] = 0.5 * total
    return out


@array_kernel
def jump_timing(r, fit, jumps, delta, dt_s, T_s, beta, close_ratio, slow_share, slow_T_s, free, gain, lag_s, window,
                resolved, slow_direction=0):
    """Position change (%) per sample placing each input jump at its least-squares time in its interval.

    Held for a share f of its interval, a jump moves the mean by (f - 1/2) delta[k]; f fitted on ``fit``, two passes.
    """
    n = r.size
    r = r.copy()
    out = np.zeros(n)
    shift = np.zeros(jumps.size)
    g = np.empty(window)
    q = np.empty(window)
    for _ in range(2):
        for k in range(jumps.size):
            j = jumps[k]
            m = min(window, n - j)
            closes = delta[k] < 0.0
            T = T_s[j] * (close_ratio if closes else 1.0)
            pulse_response(g, q, m, dt_s, T, beta[j], slow_share, slow_time_constant(slow_T_s, T, slow_direction, closes),
                           gain, lag_s)
            num = den = reach = 0.0
            for i in range(m):
                if not free[j + i]:
                    g[i] = 0.0
                    q[i] = 0.0
                if fit[j + i]:
                    num += (r[j + i] + shift[k] * q[i]) * q[i]
                    den += q[i] * q[i]
                reach = max(reach, abs(q[i]))
            half = 0.5 * abs(delta[k])
            new = min(max(num / den, -half), half) if den > 0.0 and half * reach >= resolved else 0.0
            for i in range(m):
                r[j + i] -= (new - shift[k]) * q[i]
                out[j + i] += (new - shift[k]) * g[i]
            shift[k] = new
    return out
