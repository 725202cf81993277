"""The feedback share (% duty) a closed-loop record needs with an exact map, from the model's closed loop.

In a pull wg_dc - u_ff is the map's error plus what the pull needs (integrator settling, turbo speeding up,
curvature between the nodes); the ECU's controller on the plant model with a map matched to the model shows
the second part alone.
"""

import numpy as np

from ecuboost.plant.conditions import Conditions
from ecuboost.sim.schedule import Schedule
from ecuboost.sim.simulate import simulate_closed_loop

SETTLE_S = 15.0
"""Hold (s) of a node's closed loop after its warm-up before its duty is read."""
READ_S = 2.0
"""Last part (s) of the hold the node's duty is the mean of."""
HOLD_TOLERANCE_KPA = 1.0
"""Largest error (kPa) of a node the model's loop holds; others take a duty limit."""
RATE_HZ = 20.0
"""Rate (Hz) of a node's hold."""
SHIFT_PCT = 2.0
"""Map error (% duty) of the loop's response before any correction is estimated."""
SHIFT_STEP_PCT = 0.5
"""Step (% duty) the corrections' median is rounded to for the response (the loop is not linear)."""


def node_duty(plant, calibration, N_rpm, p_ref_kPa, throttle_pct, p_amb_kPa, T_amb_K):
    """Duty (%) the model's closed loop settles at on a node, and whether it holds p_ref (else a duty limit)."""
    cols = simulate_closed_loop(plant, calibration, Schedule.constant(N_rpm, throttle_pct, np.nan, p_ref_kPa),
                                SETTLE_S, sample_rate_Hz=RATE_HZ, conditions=Conditions(p_amb_kPa, T_amb_K))
    last = cols["t"] >= cols["t"][-1] - READ_S
    error = float(np.mean(cols["p_ref"][last] - cols["p_ic_true"][last]))
    if abs(error) > HOLD_TOLERANCE_KPA:
        return (calibration.u_hi if error > 0.0 else calibration.u_lo), False
    return min(max(float(np.mean(cols["wg_dc"][last])), calibration.u_lo), calibration.u_hi), True


def matched_map(plant, calibration, nodes, throttle_pct, p_amb_kPa, T_amb_K):
    """``calibration`` with the duty (%) at ``nodes`` set to the model's held duty, and the number held."""
    duty = [list(row) for row in calibration.ff_duty]
    ny = len(calibration.ff_p_ref)
    held = 0
    for node in nodes:
        i, j = divmod(int(node), ny)
        duty[i][j], holds = node_duty(plant, calibration, float(calibration.ff_N[i]), float(calibration.ff_p_ref[j]),
                                      throttle_pct[node], p_amb_kPa, T_amb_K)
        held += holds
    return calibration.updated({"feedforward": {"duty": duty}}, "feedforward map matched to the model"), held


def needed_share(plant, calibration, data, parts):
    """Feedback share wg_dc - u_ff (% duty) of the model's closed loop over the records ``parts`` of ``data``."""
    out = np.zeros(len(data))
    for part in parts:
        rows = slice(part.start, part.stop)
        t = data["t"][rows] - data["t"][part.start]
        values = np.column_stack([data["N"][rows], data["throttle"][rows], np.full(t.size, np.nan),
                                  data["p_ref"][rows]])
        cols = simulate_closed_loop(plant, calibration, Schedule(t, values, np.ones(t.size)), float(t[-1]),
                                    sample_rate_Hz=data.fs_hz, conditions=Conditions(
                                        float(np.median(data["p_amb"][rows])), float(np.median(data["T_amb"][rows]))))
        out[rows] = np.interp(t, cols["t"], cols["wg_dc"] - cols["u_ff"])
    return out


def shifted_map(calibration, nodes, shift_pct):
    """``calibration`` with the duty at ``nodes`` lowered by shift_pct (%), within u_lo..u_hi."""
    duty = np.array(calibration.ff_duty, dtype=float)
    flat = duty.reshape(-1)
    flat[np.asarray(nodes, dtype=int)] -= shift_pct
    duty = np.clip(duty, calibration.u_lo, calibration.u_hi)
    return calibration.updated({"feedforward": {"duty": duty.tolist()}}, f"feedforward map lowered by {shift_pct:g} %")


def shift_for(corrections_pct):
    """Map error (% duty) standing for ``corrections_pct``: their median, on the SHIFT_STEP_PCT grid."""
    c = np.asarray(corrections_pct, dtype=float)
    c = c[c != 0.0]
    if c.size == 0:
        return SHIFT_PCT
    m = float(np.median(c))
    return float(np.copysign(max(round(abs(m) / SHIFT_STEP_PCT), 1) * SHIFT_STEP_PCT, m))


def response(plant, exact, nodes, data, parts, needed, shift_pct):
    """Share (0..1) of a map error of shift_pct (%) at ``nodes`` the model's loop shows over ``parts``."""
    lowered = needed_share(plant, shifted_map(exact, nodes, shift_pct), data, parts)
    return (lowered - needed) / shift_pct
