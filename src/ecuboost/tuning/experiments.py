"""Open-loop experiments at a held speed: settle, duty steps, duty sweeps (thesis 3.2.1).

A rig has ``record(wg_dc_pct, N_rpm, duration_s, rate_hz) -> (t_s, p_ic_kPa)``.
"""

import numpy as np

from ecuboost.measured import MeasuredData
from ecuboost.plant.conditions import Conditions

LOG_RATE_HZ = 100.0
"""Sample rate of recorded experiments (Hz)."""


class SimRig:
    """The plant simulator as a rig at fixed throttle (%) and ambient (kPa, K), on the verification's compiled loop."""

    def __init__(self, params, p_amb_kPa=101.3, T_amb_K=298.0, throttle_pct=100.0, dt_s=0.001):
        """A plant at rest."""
        from ecuboost.sim.simulate import Loop

        self.loop = Loop(params, None, Conditions(p_amb_kPa, T_amb_K, dt_s))
        self.throttle_pct = float(throttle_pct)
        self.time_s = 0.0

    def record(self, wg_dc_pct, N_rpm, duration_s, rate_hz=LOG_RATE_HZ):
        """Advance ``duration_s`` (s) at duty (%) and speed (rpm): (t_s, p_ic_kPa)."""
        from ecuboost.sim.schedule import Schedule
        from ecuboost.sim.simulate import ROW_NAMES

        n_steps = self.loop.steps_for(duration_s)
        rows = np.full((int(round(duration_s * rate_hz)) + 1, len(ROW_NAMES)), np.nan)
        self.loop.run(Schedule.constant(float(N_rpm), self.throttle_pct, float(wg_dc_pct)), n_steps, rows,
                      1.0 / rate_hz)
        start, self.time_s = self.time_s, self.time_s + n_steps * self.loop.dt_s
        return start + np.arange(1, len(rows)) / rate_hz, rows[1:, ROW_NAMES.index("p_ic")].copy()


SETTLE_TOL_KPA = 0.05
"""Settled when the means of two consecutive windows differ by less (kPa)."""


def record_until_settled(rig, wg_dc_pct, N_rpm, min_s, rate_hz=LOG_RATE_HZ, *, window_s=1.0, max_s=30.0,
                         tol_kPa=SETTLE_TOL_KPA):
    """(t_s, p_ic_kPa) of at least ``min_s`` s, then until two ``window_s`` means agree."""
    parts = [rig.record(wg_dc_pct, N_rpm, max(min_s, 2.0 * window_s), rate_hz)]
    n = int(round(window_s * rate_hz))
    for _ in range(int(max_s / window_s)):
        p = parts[-1][1] if len(parts) == 1 else np.concatenate([parts[-2][1], parts[-1][1]])
        if abs(np.mean(p[-n:]) - np.mean(p[-2 * n:-n])) < tol_kPa:
            break
        parts.append(rig.record(wg_dc_pct, N_rpm, window_s, rate_hz))
    return np.concatenate([t for t, _ in parts]), np.concatenate([p for _, p in parts])


def steady_boost(rig, wg_dc_pct, N_rpm, window_s=1.0):
    """Settled mean boost (kPa) at ``wg_dc_pct`` (%) and ``N_rpm``."""
    p = record_until_settled(rig, wg_dc_pct, N_rpm, 2.0 * window_s, window_s=window_s)[1]
    return float(np.mean(p[-int(round(window_s * LOG_RATE_HZ)):]))


def duty_sweep(rig, N_rpm, duties_pct):
    """Steady boost (kPa) per duty (%), swept in order."""
    return np.array([steady_boost(rig, u, N_rpm) for u in duties_pct])


def step_experiment(rig, N_rpm, u0_pct, u1_pct, *, pre_s=1.0, post_s=6.0, rate_hz=LOG_RATE_HZ):
    """MeasuredData of a settled step ``u0_pct`` -> ``u1_pct`` (%), ``pre_s`` before, ``post_s`` after."""
    steady_boost(rig, u0_pct, N_rpm)
    t0, p0 = rig.record(u0_pct, N_rpm, pre_s, rate_hz)
    t1, p1 = record_until_settled(rig, u1_pct, N_rpm, post_s, rate_hz)
    # the duty logged with a sample is the command applied from that sample on
    t = np.concatenate([t0, t1]) - t0[0]
    columns = {"t": t, "N": np.full(len(t), float(N_rpm)),
               "wg_dc": np.concatenate([np.full(len(t0) - 1, u0_pct), np.full(len(t1) + 1, u1_pct)]),
               "p_ic": np.concatenate([p0, p1])}
    return MeasuredData(columns, f"step {u0_pct:.4g} -> {u1_pct:.4g} % at {N_rpm:.0f} rpm")
