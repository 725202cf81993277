"""The feedback share a closed-loop record needs with an exact feedforward map, from the model's closed loop.

In a pull the feedback share wg_dc - u_ff is the map's error plus what the pull itself needs: the integrator
settling after the spool, the turbo speeding up with the engine, and the map's linear interpolation between
its nodes where the plant's need is curved (several % duty between the lower speed rows). The model's closed
loop (the ECU's controller on the plant model) run on a map matched to the model at the nodes the record
uses, driven by the record's speed, throttle and p_ref, shows that second part alone: the map's error is
the record's feedback share minus the model's. A map error does not show in full at once: the loop, started from
the record's first inputs, takes its integrator there, held while boost is outside the integrator band (the spool).
The loop run on the map shifted at every node gives that response to a map error, 0 to 1 per % of error.
"""

import numpy as np

from ecuboost.plant.conditions import Conditions
from ecuboost.sim.schedule import Schedule
from ecuboost.sim.simulate import simulate_closed_loop

SETTLE_S = 15.0
"""A node's closed loop is held this long (s) after its warm-up before its duty is read."""
READ_S = 2.0
"""The node's duty (%) is the mean over the last READ_S (s) of its hold."""
HOLD_TOLERANCE_KPA = 1.0
"""A node the model's closed loop holds within this (kPa) of its p_ref takes the held duty; others a duty limit."""
RATE_HZ = 20.0
"""Rate (Hz) a node's hold is recorded at."""
SHIFT_PCT = 2.0
"""Map error (% duty) whose response the loop is run with before any correction is estimated."""
SHIFT_STEP_PCT = 0.5
"""The loop's response is not linear in the map error (the scheduled Kp, the integrator band): it is run with the
corrections' median, rounded to this step (% duty)."""


def node_duty(plant, calibration, N_rpm, p_ref_kPa, throttle_pct, p_amb_kPa, T_amb_K):
    """Duty (%) the model's closed loop settles at held at N_rpm, throttle_pct and p_ref_kPa, and whether it holds
    p_ref there; where it cannot, the duty limit boost stays on the wrong side of (u_hi below p_ref, u_lo above)."""
    cols = simulate_closed_loop(plant, calibration, Schedule.constant(N_rpm, throttle_pct, np.nan, p_ref_kPa),
                                SETTLE_S, sample_rate_Hz=RATE_HZ, conditions=Conditions(p_amb_kPa, T_amb_K))
    last = cols["t"] >= cols["t"][-1] - READ_S
    error = float(np.mean(cols["p_ref"][last] - cols["p_ic_true"][last]))
    if abs(error) > HOLD_TOLERANCE_KPA:
        return (calibration.u_hi if error > 0.0 else calibration.u_lo), False
    return min(max(float(np.mean(cols["wg_dc"][last])), calibration.u_lo), calibration.u_hi), True


def matched_map(plant, calibration, nodes, throttle_pct, p_amb_kPa, T_amb_K):
    """``calibration`` with the feedforward duty at the flat grid ``nodes`` set to the model's held duty (%), or the
    duty limit where the model cannot hold the node's p_ref; also the number of nodes held."""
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
    """Feedback share wg_dc - u_ff (% duty) the model's closed loop on ``calibration`` shows over the records
    ``parts`` of ``data``, driven by their speed, throttle and p_ref (linear between samples); 0 elsewhere."""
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
    """``calibration`` with the feedforward duty at the flat grid ``nodes`` lowered by shift_pct (%), within u_lo..u_hi."""
    duty = np.array(calibration.ff_duty, dtype=float)
    flat = duty.reshape(-1)
    flat[np.asarray(nodes, dtype=int)] -= shift_pct
    duty = np.clip(duty, calibration.u_lo, calibration.u_hi)
    return calibration.updated({"feedforward": {"duty": duty.tolist()}}, f"feedforward map lowered by {shift_pct:g} %")


def shift_for(corrections_pct):
    """Map error (% duty) whose response stands for ``corrections_pct`` (%): their median rounded to SHIFT_STEP_PCT, at
    least one step in size; SHIFT_PCT without any."""
    c = np.asarray(corrections_pct, dtype=float)
    c = c[c != 0.0]
    if c.size == 0:
        return SHIFT_PCT
    m = float(np.median(c))
    return float(np.copysign(max(round(abs(m) / SHIFT_STEP_PCT), 1) * SHIFT_STEP_PCT, m))


def response(plant, exact, nodes, data, parts, needed, shift_pct):
    """Share of a map error of shift_pct (%) at the ``nodes`` of the ``exact`` map that the feedback share of the
    model's closed loop shows over ``parts`` of ``data`` (0: not yet, 1: in full), given the share ``needed`` (%)."""
    lowered = needed_share(plant, shifted_map(exact, nodes, shift_pct), data, parts)
    return (lowered - needed) / shift_pct
