"""ECU tick: feedforward map plus discrete PID at fixed step Ts (thesis ch. 3, fig. 3.1).

Bad input or overboost gives the fail-safe duty; memory is committed only after a finite output.
"""

import math

from ecuboost.numeric.compiled import kernel
from ecuboost.controller.layout import (
    FAULT_N_NONFINITE, FAULT_N_RANGE, FAULT_NUMERIC, FAULT_OVERBOOST, FAULT_R_NONFINITE, FAULT_R_RANGE,
    FAULT_Y_NONFINITE, FAULT_Y_RANGE, OUT_D, OUT_FAULT, OUT_FF_LEARN, OUT_I, OUT_KP, OUT_P, OUT_SAT, OUT_U,
    OUT_U_FF, P_ADAPT_BAND, P_ADAPT_BAND_N, P_ADAPT_ON, P_ADAPT_RATE, P_ADAPT_SETTLE, P_I_LIM_PCT, P_I_LIM_REL, P_INT_ON,
    P_I_LEAD_LEN, P_I_LEAD_OFF, P_KI_AFTER, P_KI_BETA, P_KI_E1, P_KI_E2, P_BETA_D, P_E1, P_E2, P_FAILSAFE, P_FF_DUTY_OFF,
    P_FF_N_LEN, P_FF_N_OFF, P_FF_P_LEN, P_FF_P_OFF, P_I_BAND_LEN, P_I_BAND_OFF, P_KD_LEN, P_KD_OFF, P_KI_LEN, P_KI_OFF,
    P_KP_BETA, P_KP_BETA_NEG, P_KP_LEN, P_KP_OFF, P_N_MAX, P_N_MIN, P_OB_HYST, P_OVERBOOST, P_R_MAX,
    P_R_MIN, P_TF_LEN, P_TF_OFF, P_TS, P_U_HI, P_U_LO, P_Y_MAX, P_Y_MIN, S_D, S_ED_PREV, S_I,
    S_LEARNED, S_N_HELD, S_OVERBOOST, S_R_HELD, S_R_TIME, S_RESTART, STATE_LEN,
)
from ecuboost.controller.adaptation import learn
from ecuboost.numeric.tables import bilinear, interp1, locate


@kernel
def input_faults(x, lo, hi, bit_nonfinite, bit_range):
    """Fault bits: bit_nonfinite if NaN/inf, bit_range outside [lo, hi]."""
    if not math.isfinite(x):
        return bit_nonfinite
    if x < lo or x > hi:
        return bit_range
    return 0


@kernel
def gain_at(params, off_index, len_index, N_rpm):
    """Gain table at params[off_index], params[len_index], at N (rpm)."""
    return interp1(params, int(params[off_index]), int(params[len_index]), N_rpm)


@kernel
def setpoint(params, r_kPa):
    """Fault bits of reference r (kPa)."""
    return input_faults(r_kPa, params[P_R_MIN], params[P_R_MAX], FAULT_R_NONFINITE, FAULT_R_RANGE)


@kernel
def observe(params, state, y_kPa, N_rpm):
    """Fault bits of y (kPa), N (rpm); overboost latch from a valid y."""
    y_bits = input_faults(y_kPa, params[P_Y_MIN], params[P_Y_MAX], FAULT_Y_NONFINITE, FAULT_Y_RANGE)
    if y_bits == 0:
        if y_kPa > params[P_OVERBOOST]:
            state[S_OVERBOOST] = 1.0
        elif y_kPa < params[P_OVERBOOST] - params[P_OB_HYST]:
            state[S_OVERBOOST] = 0.0
    bits = y_bits | input_faults(N_rpm, params[P_N_MIN], params[P_N_MAX], FAULT_N_NONFINITE, FAULT_N_RANGE)
    if state[S_OVERBOOST] != 0.0:
        bits |= FAULT_OVERBOOST
    return bits


@kernel
def map_cell(params, r_kPa, N_rpm):
    """(j0, j1, fx) on p_ref, (i0, i1, fy) on N of (r kPa, N rpm), clamped."""
    j0, j1, fx = locate(params, int(params[P_FF_P_OFF]), int(params[P_FF_P_LEN]), r_kPa)
    i0, i1, fy = locate(params, int(params[P_FF_N_OFF]), int(params[P_FF_N_LEN]), N_rpm)
    return j0, j1, fx, i0, i1, fy


@kernel
def feedforward(params, state, j0, j1, fx, i0, i1, fy):
    """(map + learned, learned) duty (%); learned 0 with adaptation off."""
    n_p = int(params[P_FF_P_LEN])
    u_map = bilinear(params, int(params[P_FF_DUTY_OFF]), n_p, j0, j1, fx, i0, i1, fy)
    if params[P_ADAPT_ON] == 0.0:
        return u_map, 0.0
    learned = bilinear(state, S_LEARNED, n_p, j0, j1, fx, i0, i1, fy)
    return u_map + learned, learned


@kernel
def schedule_factor(mag_kPa, e1_kPa, e2_kPa, beta):
    """Thesis 4.2.1 gain factor at |e| (kPa): 1 to e1, linear to beta at e2, then beta."""
    if mag_kPa <= e1_kPa:
        return 1.0
    if mag_kPa >= e2_kPa:
        return beta
    return 1.0 + (beta - 1.0) * (mag_kPa - e1_kPa) / (e2_kPa - e1_kPa)


@kernel
def scheduled_kp(params, e_kPa, N_rpm):
    """Kp(e) (%/kPa) = Kp0 schedule_factor, thesis 4.2.1; beta kp_beta (e > 0), kp_beta_neg (e < 0)."""
    beta = params[P_KP_BETA] if e_kPa > 0.0 else params[P_KP_BETA_NEG]
    return gain_at(params, P_KP_OFF, P_KP_LEN, N_rpm) * schedule_factor(abs(e_kPa), params[P_E1], params[P_E2], beta)


@kernel
def filtered_derivative(params, state, e_d_kPa, N_rpm):
    """d_n (kPa/s), eq. 3.4, of e_d = beta_d r - y (kPa); zero step on restart."""
    tf = gain_at(params, P_TF_OFF, P_TF_LEN, N_rpm)
    step = 0.0 if state[S_RESTART] != 0.0 else e_d_kPa - state[S_ED_PREV]
    return (tf * state[S_D] + step) / (tf + params[P_TS])


@kernel
def pushes_into_limit(params, u_pct, step_pct):
    """Whether step (%) pushes u (%) further into its limit."""
    return (u_pct >= params[P_U_HI] and step_pct > 0.0) or (u_pct <= params[P_U_LO] and step_pct < 0.0)


@kernel
def banded_integral(params, state, e_kPa, N_rpm, u_rest):
    """I_n = I_(n-1) + Ki Ts e (%); held beyond the band at N or at a limit."""
    step = gain_at(params, P_KI_OFF, P_KI_LEN, N_rpm) * params[P_TS] * e_kPa
    if abs(e_kPa) > gain_at(params, P_I_BAND_OFF, P_I_BAND_LEN, N_rpm) or pushes_into_limit(
            params, u_rest + state[S_I], step):
        return state[S_I]
    return state[S_I] + step


@kernel
def bounded_integral(params, state, e_kPa, N_rpm, u_rest, u_ff, d_kPa_s, held_s):
    """I_n = I_(n-1) + Ki f(|e|) Ts (e + lead d_n) (%).

    Held at a limit it pushes into; |I| <= limit_rel u_ff + limit_pct, u_lo - u_ff <= I <= u_hi - u_ff (%);
    f = 1 once r has held ki_after_s.
    """
    factor = 1.0
    if held_s >= params[P_KI_AFTER]:
        factor = schedule_factor(abs(e_kPa), params[P_KI_E1], params[P_KI_E2], params[P_KI_BETA])
    predicted = e_kPa + gain_at(params, P_I_LEAD_OFF, P_I_LEAD_LEN, N_rpm) * d_kPa_s
    step = gain_at(params, P_KI_OFF, P_KI_LEN, N_rpm) * factor * params[P_TS] * predicted
    i = state[S_I]
    if not pushes_into_limit(params, u_rest + i, step):
        i += step
    bound = params[P_I_LIM_REL] * max(u_ff, 0.0) + params[P_I_LIM_PCT]
    i = max(i, max(-bound, params[P_U_LO] - u_ff))
    return min(i, min(bound, params[P_U_HI] - u_ff))


@kernel
def integrate(params, state, e_kPa, N_rpm, u_rest, u_ff, d_kPa_s, held_s):
    """I_n (%): bounded_integral if [integral] is on, else banded_integral."""
    if params[P_INT_ON] != 0.0:
        return bounded_integral(params, state, e_kPa, N_rpm, u_rest, u_ff, d_kPa_s, held_s)
    return banded_integral(params, state, e_kPa, N_rpm, u_rest)


@kernel
def reference_held_s(params, state, r_kPa, N_rpm):
    """Time (s) r and N stayed within the adaptation bands; 0 on a move."""
    if abs(r_kPa - state[S_R_HELD]) > params[P_ADAPT_BAND] or abs(N_rpm - state[S_N_HELD]) > params[P_ADAPT_BAND_N]:
        return 0.0
    return state[S_R_TIME] + params[P_TS]


@kernel
def fail_safe(params, state, out, faults):
    """Fail-safe duty (%) and fault bits out, PID memory held; returns the duty."""
    u = params[P_FAILSAFE]
    state[S_RESTART] = 1.0
    out[OUT_U] = u
    out[OUT_U_FF] = 0.0
    out[OUT_P] = 0.0
    out[OUT_I] = state[S_I]
    out[OUT_D] = 0.0
    out[OUT_KP] = 0.0
    out[OUT_SAT] = 0.0
    out[OUT_FAULT] = faults
    out[OUT_FF_LEARN] = 0.0
    return u


@kernel
def tick(params, state, out, r_kPa, y_kPa, N_rpm):
    """One tick Ts: wastegate duty (%) for r, y (kPa), N (rpm)."""
    # setpoint -> observe: any bad input or overboost falls back to the fail-safe duty
    faults = setpoint(params, r_kPa) | observe(params, state, y_kPa, N_rpm)
    if faults != 0:
        return fail_safe(params, state, out, faults)
    # feedforward: the map at (r, N), plus the learned correction there
    j0, j1, fx, i0, i1, fy = map_cell(params, r_kPa, N_rpm)
    u_ff, learned = feedforward(params, state, j0, j1, fx, i0, i1, fy)
    # feedback: scheduled P, filtered D on e_d (eq. 3.4), I with conditional integration
    e = r_kPa - y_kPa
    kp = scheduled_kp(params, e, N_rpm)
    p = kp * e
    e_d = params[P_BETA_D] * r_kPa - y_kPa
    d_filt = filtered_derivative(params, state, e_d, N_rpm)
    d = gain_at(params, P_KD_OFF, P_KD_LEN, N_rpm) * d_filt
    held_s = reference_held_s(params, state, r_kPa, N_rpm)
    i = integrate(params, state, e, N_rpm, u_ff + p + d, u_ff, d_filt, held_s)
    # output: clamp to [u_lo, u_hi] (at a limit counts as saturated), then commit the memory
    u = u_ff + p + i + d
    if not math.isfinite(u):
        return fail_safe(params, state, out, FAULT_NUMERIC)
    sat = 0.0
    if u >= params[P_U_HI]:
        u = params[P_U_HI]
        sat = 1.0
    elif u <= params[P_U_LO]:
        u = params[P_U_LO]
        sat = -1.0
    # adaptation: settled on target, unsaturated and fault-free, a share of the integral moves into the table
    if params[P_ADAPT_ON] != 0.0 and held_s >= params[P_ADAPT_SETTLE] and sat == 0.0 and abs(
            e) <= params[P_ADAPT_BAND]:
        moved = learn(params, state, i * params[P_ADAPT_RATE] * params[P_TS], j0, j1, fx, i0, i1, fy)
        i -= moved
        u_ff += moved
        learned += moved
    state[S_I] = i
    state[S_D] = d_filt
    state[S_ED_PREV] = e_d
    state[S_RESTART] = 0.0
    if held_s == 0.0:
        state[S_R_HELD] = r_kPa
        state[S_N_HELD] = N_rpm
    state[S_R_TIME] = held_s
    out[OUT_U] = u
    out[OUT_U_FF] = u_ff
    out[OUT_P] = p
    out[OUT_I] = i
    out[OUT_D] = d
    out[OUT_KP] = kp
    out[OUT_SAT] = sat
    out[OUT_FAULT] = 0.0
    out[OUT_FF_LEARN] = learned
    return u


@kernel
def reset(state):
    """Reset PID memory in place, bumpless next tick; the learned table stays."""
    for k in range(STATE_LEN):
        state[k] = 0.0
    state[S_RESTART] = 1.0
