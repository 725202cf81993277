"""Actuator submodels of :mod:`ecuboost.plant` evaluated over whole records (thesis chapter 2).

Pressure: duty (%) -> hysteresis (play) -> map eq 2.4 / 2.5 / plateau -> transport delay (s).
Position: actuator pressure (kPa) -> eq 2.1 (gain ratio, p0 offset per sample) -> dynamics eq 2.6.
"""

import numpy as np

from ecuboost.numeric.compiled import array_kernel
from ecuboost.numeric import actuator, dynamics
from ecuboost.numeric.tables import interp_clamped


@array_kernel
def pressure_series(shape, u_pct, p_ac_kPa, p_bc_kPa, u_min, u_max, alpha, plateau_pct):
    """Actuator pressure (kPa) per sample from duty (%) and feeding pressures (kPa), map shape code SHAPE_*."""
    out = np.empty(u_pct.size)
    for i in range(u_pct.size):
        out[i] = actuator.actuator_pressure(shape, u_pct[i], p_ac_kPa[i], p_bc_kPa[i], u_min, u_max, alpha,
                                            plateau_pct)
    return out


@array_kernel
def play(u_pct, width_pct):
    """Duty (%) seen through the actuator hysteresis of total width width_pct (%) over the series u_pct."""
    out = np.empty(u_pct.size)
    held = u_pct[0]
    for i in range(u_pct.size):
        held = actuator.hysteresis(u_pct[i], held, width_pct)
        out[i] = held
    return out


def delayed(t_s, x, delay_s):
    """Series x delayed by delay_s (s) on the time grid t_s (s), linearly interpolated, held at the start."""
    if delay_s <= 0.0:
        return x
    return np.interp(t_s - delay_s, t_s, x)


@array_kernel
def static_position(p_wg_kPa, N_rpm, table_N, table_k, table_p0, ratio, dp0_kPa):
    """Static wastegate position (%), eq 2.1 with Table 2.1 in N (rpm); gain ratio and p0 offset (kPa) per sample."""
    out = np.empty(p_wg_kPa.size)
    for i in range(p_wg_kPa.size):
        k = interp_clamped(N_rpm[i], table_N, table_k) * ratio[i]
        p0 = interp_clamped(N_rpm[i], table_N, table_p0) + dp0_kPa[i]
        out[i] = actuator.position_from_pressure(p_wg_kPa[i], k, p0)
    return out


@array_kernel
def lead_lag(x, dt_s, T_s, beta):
    """Response of (beta*T*s + 1)/(T*s + 1)^2 (eq 2.6, exact ZOH at dt_s) to x, at rest on x[0]; T_s, beta per sample."""
    out = np.empty(x.size)
    state = np.full(2, x[0])
    for i in range(x.size):
        e, h = dynamics.position_coefficients(T_s[i], dt_s)
        out[i] = beta[i] * state[0] + (1.0 - beta[i]) * state[1]
        dynamics.position_step(state, e, h, beta[i], x[i])
    return out
