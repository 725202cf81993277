"""Turbocharged SI engine mean value model, thesis wastegate (Eriksson [2], [4]); explicit Euler, outflows implicit.
"""

import math

import numpy as np

from ecuboost.budget import check_memory
from ecuboost.numeric.compiled import kernel
from ecuboost.numeric.actuator import SHAPE_LINEAR, actuator_pressure, hysteresis, position_from_pressure
from ecuboost.numeric.tables import interp_clamped
from ecuboost.numeric.dynamics import (
    delay_length, delay_step_at, first_order_step, lag_factor, position_coefficients, position_step_at,
)
from ecuboost.plant.layout import (
    O_LEN, O_M_AIR, O_M_CYL, O_P_AC, O_P_BC, O_P_EM, O_P_IC, O_P_IC_TRUE, O_P_IM, O_P_SENS, O_P_WG, O_T_AC,
    O_WG_POS, O_W_TC, S_BETA, S_DELAY_IDX, S_DT, S_E, S_E_CLOSE, S_H, S_H_CLOSE, S_K, S_LAG_E, S_LEN, S_N_CACHE,
    S_P0, S_PHASE, S_P_AC, S_P_BC, S_P_EM, S_P_IC, S_P_IM, S_P_SENS, S_SLOW, S_SLOW_E, S_TIME, S_U_HELD, S_W_TC, S_X1,
)
from ecuboost.plant.parameters import (
    P_AFR, P_ALPHA, P_A_AF, P_A_IC, P_A_T, P_A_TH_LEAK, P_A_TH_MAX, P_A_WG, P_BIAS, P_BSR_OPT, P_CLOSE_RATIO, P_CP_AIR,
    P_CP_EXH,
    P_DELAY, P_DYN_LEN, P_DYN_OFF, P_ETAC_MAX, P_ETAC_MIN, P_ETAC_OPT, P_ETAC_U, P_ETAC_W, P_ETAT_MAX, P_ETAT_W,
    P_ETA_VOL, P_EXH_DROP, P_FRIC, P_GAIN_RATIO, P_GAMMA_AIR, P_GAMMA_EXH, P_HYST, P_IC_EFF, P_J, P_LAG, P_LAMBDA,
    P_LIN_UMAX, P_LIN_UMIN, P_PHI_MAX, P_PI_LIN, P_PLATEAU, P_POS_LEN, P_POS_OFF, P_PSI_CRIT_AIR, P_PSI_CRIT_EXH,
    P_PSI_LIN_AIR, P_PSI_LIN_EXH, P_PSI_MAX, P_PULSE, P_QUAD_UMAX, P_QUAD_UMIN, P_RC, P_RT, P_R_AIR, P_R_EXH,
    P_SHAPE, P_SLOW_DIR, P_SLOW_SHARE, P_SLOW_T, P_TEM0, P_TEM_K, P_TEM_MAX, P_TOL, P_T_SCALE, P_U_REF, P_VD, P_V_EM, P_V_IC,
    P_V_IM, P_W_MIN,
)
from ecuboost.numeric.restriction import downstream_pressure, outlet_temperature_from_head, psi_squared, upstream_for_psi
from ecuboost.numeric.sensors import PULSATION_HZ_PER_RPM

N_CACHE_RPM = 0.5
"""Speed change (rpm) that re-interpolates the eq. 2.1 and 2.6 coefficients."""


@kernel
def psi_with_power(pi, x, gamma, pi_lin, psi_lin, psi_crit):
    """(Psi, dPsi/dpi), eq. 2.2c, linear above pi_lin."""
    if pi >= pi_lin:
        slope = -psi_lin / (1.0 - pi_lin)
        return slope * (pi - 1.0), slope
    if x <= 2.0 / (gamma + 1.0):
        return psi_crit, 0.0
    square, slope = psi_squared(pi, x, gamma)
    value = math.sqrt(square)
    return value, slope / (2.0 * value)


@kernel
def psi_linearised(pi, gamma, pi_lin, psi_lin, psi_crit):
    """(Psi, dPsi/dpi), eq. 2.2c; choked below, linear above pi_lin."""
    x = pi ** ((gamma - 1.0) / gamma) if pi < pi_lin else 1.0
    return psi_with_power(pi, x, gamma, pi_lin, psi_lin, psi_crit)


@kernel
def compressor(params, p_bc_kPa, p_ac_kPa, T_bc_K, w_rad_s):
    """Flow (kg/s), power (W), T_ac (K, eq. 2.3)."""
    gamma = params[P_GAMMA_AIR]
    cp = params[P_CP_AIR]
    u_tip = params[P_RC] * max(w_rad_s, params[P_W_MIN])
    pi_c = max(p_ac_kPa / p_bc_kPa, 1e-3)
    head = pi_c ** ((gamma - 1.0) / gamma) - 1.0
    psi_c = 2.0 * cp * T_bc_K * head / (u_tip * u_tip)
    ratio = max(psi_c, 0.0) / params[P_PSI_MAX]
    phi_rel = math.sqrt(1.0 - ratio * ratio) if ratio < 1.0 else 0.0
    rho = 1000.0 * p_bc_kPa / (params[P_R_AIR] * T_bc_K)
    area = math.pi * params[P_RC] * params[P_RC]
    m_c = rho * area * u_tip * params[P_PHI_MAX] * phi_rel
    d = phi_rel - params[P_ETAC_OPT]
    over = max(u_tip / params[P_U_REF] - 1.0, 0.0)
    eta = max(params[P_ETAC_MAX] - params[P_ETAC_W] * d * d - params[P_ETAC_U] * over * over, params[P_ETAC_MIN])
    # eq. 2.3 at max(pi_c, 1): the head computed above, none below a ratio of 1 (1^x is exactly 1)
    T_ac = outlet_temperature_from_head(T_bc_K, head if pi_c >= 1.0 else 0.0, eta)
    return m_c, m_c * cp * (T_ac - T_bc_K), T_ac


@kernel
def throttle_area(params, throttle_pct):
    """Throttle area (m^2) at opening (%)."""
    theta = min(max(throttle_pct, 0.0), 100.0)
    return params[P_A_TH_LEAK] + (params[P_A_TH_MAX] - params[P_A_TH_LEAK]) * (1.0 - math.cos(math.pi * theta / 200.0))


@kernel
def cylinder_flow(params, p_im_kPa, T_im_K, N_rpm):
    """Air flow (kg/s): eta p V_d N/(120 R T)."""
    return params[P_ETA_VOL] * 1000.0 * p_im_kPa * params[P_VD] * N_rpm / (120.0 * params[P_R_AIR] * T_im_K)


@kernel
def exhaust_temperature(params, m_cyl_kg_s):
    """T_em (K), linear in air flow, capped."""
    return min(params[P_TEM0] + params[P_TEM_K] * m_cyl_kg_s, params[P_TEM_MAX])


@kernel
def turbine_power(params, m_t_kg_s, T_em_K, x_t, w_rad_s):
    """Turbine power (W), x_t = (p_at/p_em)^((gamma-1)/gamma)."""
    cp = params[P_CP_EXH]
    drop = 1.0 - x_t
    if drop <= 0.0 or m_t_kg_s <= 0.0:
        return 0.0
    bsr = params[P_RT] * w_rad_s / math.sqrt(2.0 * cp * T_em_K * drop)
    d = bsr / params[P_BSR_OPT] - 1.0
    eta = max(params[P_ETAT_MAX] * (1.0 - params[P_ETAT_W] * d * d), 0.0)
    return params[P_T_SCALE] * m_t_kg_s * cp * T_em_K * eta * drop


@kernel
def slow_factor(state, direction, opening):
    """exp(-dt/T) of a slow-mode step, T fast where it does not act."""
    if direction == 0 or (direction == 1) != opening:
        return state[S_SLOW_E]
    return state[S_E] if opening else state[S_E_CLOSE]


@kernel
def actuator_step(params, state, wg_dc_pct, N_rpm, p_ac_kPa, p_bc_kPa):
    """One actuator step: (delayed p_wg kPa, wg_pos %)."""
    u = hysteresis(wg_dc_pct, state[S_U_HELD], params[P_HYST])
    state[S_U_HELD] = u
    shape = int(params[P_SHAPE])
    if shape == SHAPE_LINEAR:
        u_min, u_max = params[P_LIN_UMIN], params[P_LIN_UMAX]
    else:
        u_min, u_max = params[P_QUAD_UMIN], params[P_QUAD_UMAX]
    p_static = actuator_pressure(shape, u, p_ac_kPa, p_bc_kPa, u_min, u_max, params[P_ALPHA], params[P_PLATEAU])
    p_wg, idx = delay_step_at(state, S_LEN, state.shape[0] - S_LEN, int(state[S_DELAY_IDX]), p_static)
    state[S_DELAY_IDX] = idx
    if abs(N_rpm - state[S_N_CACHE]) >= N_CACHE_RPM:
        off, n = int(params[P_POS_OFF]), int(params[P_POS_LEN])
        axis = params[off:off + n]
        state[S_K] = params[P_GAIN_RATIO] * interp_clamped(N_rpm, axis, params[off + n:off + 2 * n])
        state[S_P0] = interp_clamped(N_rpm, axis, params[off + 2 * n:off + 3 * n])
        doff, dn = int(params[P_DYN_OFF]), int(params[P_DYN_LEN])
        daxis = params[doff:doff + dn]
        T = interp_clamped(N_rpm, daxis, params[doff + dn:doff + 2 * dn])
        state[S_BETA] = interp_clamped(N_rpm, daxis, params[doff + 2 * dn:doff + 3 * dn])
        state[S_E], state[S_H] = position_coefficients(T, state[S_DT])
        state[S_E_CLOSE], state[S_H_CLOSE] = position_coefficients(T * params[P_CLOSE_RATIO], state[S_DT])
        state[S_N_CACHE] = N_rpm
    x_static = position_from_pressure(p_wg, state[S_K], state[S_P0])
    if x_static >= state[S_X1]:  # the first lag rises: the wastegate opens
        pos = position_step_at(state, S_X1, state[S_E], state[S_H], state[S_BETA], x_static)
    else:
        pos = position_step_at(state, S_X1, state[S_E_CLOSE], state[S_H_CLOSE], state[S_BETA], x_static)
    share = params[P_SLOW_SHARE]
    if share > 0.0:  # a second, slow first-order mode carries that share of the position
        e = slow_factor(state, int(params[P_SLOW_DIR]), x_static >= state[S_SLOW])
        state[S_SLOW] = e * state[S_SLOW] + (1.0 - e) * x_static
        pos = (1.0 - share) * pos + share * state[S_SLOW]
    return p_wg, min(max(pos, 0.0), 100.0)


@kernel
def pulsation(params, state, N_rpm, phase_rad):
    """p_ic pulsation (kPa) at crank phase (rad) through the sensor lag (thesis 2.2.1)."""
    amp = params[P_PULSE]
    if amp == 0.0:
        return 0.0
    wt = 0.0
    if state[S_LAG_E] > 0.0:
        wt = 2.0 * math.pi * PULSATION_HZ_PER_RPM * N_rpm * state[S_DT] / -math.log(state[S_LAG_E])
    return amp / math.sqrt(1.0 + wt * wt) * math.sin(phase_rad - math.atan(wt))


@kernel
def intake_flows(params, p_ic_kPa, p_im_kPa, w_rad_s, p_ac_kPa, p_bc_kPa, throttle_pct, N_rpm, p_amb_kPa, T_amb_K):
    """Intake flows (kg/s), P_c (W), p_ac, p_bc (kPa), T_ac (K)."""
    gamma, R = params[P_GAMMA_AIR], params[P_R_AIR]
    # compressor map at the previous feeding pressures, then p_bc and p_ac for this flow (section 2.4.1;
    # one step of its iteration per call: T_ac from the previous p_ac)
    m_c, P_c, T_ac = compressor(params, p_bc_kPa, p_ac_kPa, T_amb_K, w_rad_s)
    p_bc = downstream_pressure(p_amb_kPa, T_amb_K, m_c, params[P_A_AF], R, gamma, params[P_TOL], p_bc_kPa)
    p_ac = upstream_for_psi(p_ic_kPa, m_c * math.sqrt(R * T_ac) / (1000.0 * params[P_A_IC] * p_ic_kPa), gamma)
    T_ic = T_ac - params[P_IC_EFF] * (T_ac - T_amb_K)
    k_th = 1000.0 * throttle_area(params, throttle_pct) / math.sqrt(R * T_ic)
    pi_th = p_im_kPa / p_ic_kPa
    psi_th, dpsi_th = psi_linearised(pi_th, gamma, params[P_PI_LIN], params[P_PSI_LIN_AIR], params[P_PSI_CRIT_AIR])
    m_th = k_th * p_ic_kPa * psi_th
    g_ic = k_th * (psi_th - pi_th * dpsi_th)
    g_im = k_th * dpsi_th
    m_cyl = cylinder_flow(params, p_im_kPa, T_ic, N_rpm)
    a_ic = R * T_ic / (1000.0 * params[P_V_IC])
    a_im = R * T_ic / (1000.0 * params[P_V_IM])
    # m_c, P_c (W), p_ac, p_bc (kPa), T_ac (K), m_th, dm_th/dp_ic, dm_th/dp_im (kg/s/kPa), m_cyl, dp/dm (kPa/kg)
    return m_c, P_c, p_ac, p_bc, T_ac, m_th, g_ic, g_im, m_cyl, a_ic, a_im


@kernel
def exhaust_flows(params, p_em_kPa, wg_pos_pct, m_cyl_kg_s, p_amb_kPa):
    """Exhaust flows (kg/s), T_em (K), turbine share."""
    m_exh = m_cyl_kg_s * (1.0 + 1.0 / (params[P_LAMBDA] * params[P_AFR]))
    T_em = exhaust_temperature(params, m_cyl_kg_s)
    p_at = p_amb_kPa + params[P_EXH_DROP] * m_exh * m_exh
    k_em = 1000.0 / math.sqrt(params[P_R_EXH] * T_em)
    a_t = params[P_A_T]
    a_all = a_t + params[P_A_WG] * wg_pos_pct / 100.0
    pi_t = p_at / p_em_kPa
    gamma = params[P_GAMMA_EXH]
    x_t = min(pi_t, 1.0) ** ((gamma - 1.0) / gamma)
    psi_t, dpsi_t = psi_with_power(pi_t, x_t, gamma, params[P_PI_LIN], params[P_PSI_LIN_EXH], params[P_PSI_CRIT_EXH])
    m_out = k_em * a_all * p_em_kPa * psi_t
    g_em = k_em * a_all * (psi_t - pi_t * dpsi_t)
    a_em = params[P_R_EXH] * T_em / (1000.0 * params[P_V_EM])
    # m_exh, m_out (kg/s), dm_out/dp_em (kg/s/kPa), dp_em/dm (kPa/kg), T_em (K), (p_at/p_em)^((g-1)/g), share
    return m_exh, m_out, g_em, a_em, T_em, x_t, a_t / a_all


@kernel
def shaft_acceleration(params, w_rad_s, P_t_W, P_c_W):
    """dw/dt (rad/s^2) = (P_t - P_c - friction)/(J w)."""
    return (P_t_W - P_c_W - params[P_FRIC] * w_rad_s * w_rad_s) / (params[P_J] * max(w_rad_s, params[P_W_MIN]))


@kernel
def plant_step(params, state, out, wg_dc_pct, throttle_pct, N_rpm, p_amb_kPa, T_amb_K):
    """One step at duty, throttle (%), N (rpm), ambient (kPa, K)."""
    dt = state[S_DT]
    p_ic, p_im, p_em, w = state[S_P_IC], state[S_P_IM], state[S_P_EM], state[S_W_TC]
    p_wg, wg_pos = actuator_step(params, state, wg_dc_pct, N_rpm, state[S_P_AC], state[S_P_BC])
    m_c, P_c, p_ac, p_bc, T_ac, m_th, g_ic, g_im, m_cyl, a_ic, a_im = intake_flows(
        params, p_ic, p_im, w, state[S_P_AC], state[S_P_BC], throttle_pct, N_rpm, p_amb_kPa, T_amb_K)
    # throttle flow linearly implicit in both pressures
    m_th = (m_th + dt * (g_ic * a_ic * m_c - g_im * a_im * m_cyl)) / (1.0 + dt * (g_ic * a_ic - g_im * a_im))
    m_exh, m_out, g_em, a_em, T_em, x_t, share_t = exhaust_flows(params, p_em, wg_pos, m_cyl, p_amb_kPa)
    # exhaust manifold outflow linearly implicit in p_em
    dp_em = dt * a_em * (m_exh - m_out) / (1.0 + dt * a_em * g_em)
    P_t = turbine_power(params, (m_out + g_em * dp_em) * share_t, T_em, x_t, w)

    state[S_P_IC] = p_ic + dt * a_ic * (m_c - m_th)
    state[S_P_IM] = p_im + dt * a_im * (m_th - m_cyl)
    state[S_P_EM] = p_em + dp_em
    state[S_W_TC] = max(w + dt * shaft_acceleration(params, w, P_t, P_c), 0.0)
    state[S_P_AC] = p_ac
    state[S_P_BC] = p_bc
    state[S_TIME] += dt
    phase = state[S_PHASE] + 2.0 * math.pi * PULSATION_HZ_PER_RPM * N_rpm * dt
    state[S_PHASE] = phase - 2.0 * math.pi if phase >= 2.0 * math.pi else phase

    # p_ic sensor: bias and first-order lag, pulsation added on top
    state[S_P_SENS] = first_order_step(state[S_P_SENS], state[S_P_IC] + params[P_BIAS], state[S_LAG_E])

    out[O_P_IC_TRUE] = state[S_P_IC]
    out[O_P_SENS] = state[S_P_SENS]
    out[O_P_IC] = state[S_P_SENS] + pulsation(params, state, N_rpm, state[S_PHASE])
    out[O_P_IM] = state[S_P_IM]
    out[O_P_AC] = p_ac
    out[O_P_BC] = p_bc
    out[O_P_WG] = p_wg
    out[O_WG_POS] = wg_pos
    out[O_M_AIR] = m_c
    out[O_W_TC] = state[S_W_TC]
    out[O_P_EM] = state[S_P_EM]
    out[O_M_CYL] = m_cyl
    out[O_T_AC] = T_ac
    return out[O_P_IC]


@kernel
def outputs_finite(out):
    """Whether all outputs are finite, without allocating."""
    total = 0.0
    for j in range(out.shape[0]):
        total += out[j] * 0.0
    return total == 0.0


def new_state(params, dt_s, p_amb_kPa, T_amb_K):
    """Rest state for step dt_s (s)."""
    arr = params.array if hasattr(params, "array") else params
    n_delay = delay_length(arr[P_DELAY], dt_s)
    check_memory(8 * n_delay, f"the actuator delay line ({arr[P_DELAY]:g} s at dt = {dt_s:g} s)", "plant")
    state = np.zeros(S_LEN + n_delay)
    state[[S_P_IC, S_P_IM, S_P_AC, S_P_BC, S_P_SENS]] = p_amb_kPa
    state[S_P_EM] = p_amb_kPa + 2.0
    state[S_W_TC] = 3000.0
    state[S_N_CACHE] = -1.0
    state[S_DT] = dt_s
    state[S_LAG_E] = lag_factor(dt_s, arr[P_LAG])
    state[S_SLOW_E] = math.exp(-dt_s / arr[P_SLOW_T])
    state[S_LEN:] = p_amb_kPa
    return state


def new_outputs():
    return np.zeros(O_LEN)
