"""The plant's steady boost per speed and duty (one open-loop staircase per speed), and the duty an error needs."""

from dataclasses import dataclass

import numpy as np

from ecuboost.plant.conditions import Conditions
from ecuboost.sim.schedule import Schedule
from ecuboost.sim.simulate import simulate_open_loop

DUTY_STEP_PCT = 5.0
"""Spacing (% duty) of the steady map's duty grid."""
WARMUP_S = 6.0
"""Hold (s) of the staircase's first duty (the plant starts at rest)."""
HOLD_S = 1.5
"""Hold (s) of every further duty; its boost is the mean of the last READ_S (s)."""
READ_S = 0.3
RATE_HZ = 20.0
"""Rate (Hz) of the staircase's record."""
OUTLIER_MAD = 4.0
"""Robust deviations (MAD x 1.4826) of a block left out of the record's sensitivity."""
MIN_GAIN_KPA_PER_PCT = 0.1
"""Local gain (kPa/%) below which the wastegate has no authority left."""


@dataclass(frozen=True)
class SteadyMap:
    """Steady boost p_kPa[i, j] (kPa) at speed N_rpm[i] and duty duty_pct[j], at one throttle."""

    N_rpm: np.ndarray
    duty_pct: np.ndarray
    p_kPa: np.ndarray

    def rows_at(self, N_rpm):
        """Steady boost (kPa) over the duty grid at each speed N_rpm, linear between speeds: (n, m)."""
        N = np.clip(np.asarray(N_rpm, float), self.N_rpm[0], self.N_rpm[-1])
        i = np.clip(np.searchsorted(self.N_rpm, N, side="right") - 1, 0, max(self.N_rpm.size - 2, 0))
        if self.N_rpm.size == 1:
            return np.repeat(self.p_kPa[:1], N.size, axis=0)
        f = ((N - self.N_rpm[i]) / (self.N_rpm[i + 1] - self.N_rpm[i]))[:, None]
        return (1.0 - f) * self.p_kPa[i] + f * self.p_kPa[i + 1]

    def boost(self, N_rpm, duty_pct):
        """Steady boost (kPa) at each (N_rpm, duty_pct), linear in both, clamped."""
        rows = self.rows_at(N_rpm)
        d = np.clip(np.asarray(duty_pct, float), self.duty_pct[0], self.duty_pct[-1])
        j = np.clip(np.searchsorted(self.duty_pct, d, side="right") - 1, 0, self.duty_pct.size - 2)
        f = (d - self.duty_pct[j]) / (self.duty_pct[j + 1] - self.duty_pct[j])
        k = np.arange(d.size)
        return (1.0 - f) * rows[k, j] + f * rows[k, j + 1]

    def duty_for(self, N_rpm, p_kPa):
        """Duty (%) whose steady boost at N_rpm is p_kPa, on each row's rising part (NaN beyond reach)."""
        rows = np.maximum.accumulate(self.rows_at(N_rpm), axis=1)
        p = np.asarray(p_kPa, float)
        j = np.sum(rows < p[:, None], axis=1)
        inside = (j > 0) & (j < self.duty_pct.size)
        k, jj = np.flatnonzero(inside), j[inside]
        lo, hi = rows[k, jj - 1], rows[k, jj]
        out = np.full(p.size, np.nan)
        out[k] = self.duty_pct[jj - 1] + (p[k] - lo) / (hi - lo) * (self.duty_pct[jj] - self.duty_pct[jj - 1])
        out[(j == 0) & (p == rows[:, 0])] = self.duty_pct[0]
        return out


def steady_map(plant, N_rpm, duty_lo_pct, duty_hi_pct, throttle_pct, p_amb_kPa, T_amb_K):
    """SteadyMap of ``plant`` at the speeds N_rpm (rpm) over duty_lo_pct..duty_hi_pct (%), throttle_pct (%)."""
    duty = np.arange(np.floor(duty_lo_pct / DUTY_STEP_PCT), np.ceil(duty_hi_pct / DUTY_STEP_PCT) + 1) * DUTY_STEP_PCT
    duty = np.clip(duty, duty_lo_pct, duty_hi_pct)
    duty = np.unique(duty)
    knots = np.r_[0.0, WARMUP_S + HOLD_S * np.arange(duty.size - 1)]
    ends = np.r_[knots[1:], knots[-1] + HOLD_S]
    p = np.empty((len(N_rpm), duty.size))
    for i, N in enumerate(N_rpm):
        values = np.column_stack([np.full(duty.size, N), np.full(duty.size, throttle_pct), duty,
                                  np.full(duty.size, np.nan)])
        cols = simulate_open_loop(plant, Schedule(knots, values, np.zeros(duty.size)), float(ends[-1]),
                                  sample_rate_Hz=RATE_HZ, conditions=Conditions(p_amb_kPa, T_amb_K))
        t, y = cols["t"], cols["p_ic_true"]
        p[i] = [float(np.mean(y[(t > end - READ_S) & (t <= end)])) for end in ends]
    return SteadyMap(np.asarray(N_rpm, float), duty, p)


def slope(steady, N_rpm, duty_pct):
    """Local gain dp_ic/dduty (kPa/%) of the steady map, central over one duty step."""
    step = 0.5 * DUTY_STEP_PCT
    return (steady.boost(N_rpm, duty_pct + step) - steady.boost(N_rpm, duty_pct - step)) / (2.0 * step)


def needed_duty(steady, N_rpm, duty_pct, error_kPa):
    """Duty (%) that moves the steady boost by error_kPa, and its secant gain (kPa/%); NaN beyond reach."""
    now = steady.boost(N_rpm, duty_pct)
    duty = steady.duty_for(N_rpm, now + np.asarray(error_kPa, float))
    moved = duty - duty_pct
    gain = np.where(np.abs(moved) > 1e-3, np.asarray(error_kPa, float) / np.where(moved == 0, 1.0, moved),
                    slope(steady, N_rpm, duty_pct))
    bad = ~np.isfinite(duty) | (gain < MIN_GAIN_KPA_PER_PCT)
    return np.where(bad, np.nan, duty), np.where(bad, np.nan, gain)


def interpolation_error(steady, N_rpm, duty_pct):
    """Signed error (kPa) of the map's linear interpolation: -f(1 - f)/2 times the second difference.

    Along duty and speed, at the nearest inner grid point; largest at the wastegate-shut knee.
    """
    def along(x, axis, values):
        """Error term (kPa) along ``axis`` of ``values`` at x."""
        if axis.size < 3:
            return np.zeros(len(x))
        i = np.clip(np.searchsorted(axis, x, side="right") - 1, 0, axis.size - 2)
        f = np.clip((x - axis[i]) / (axis[i + 1] - axis[i]), 0.0, 1.0)
        j, k = np.clip(np.where(f < 0.5, i, i + 1), 1, axis.size - 2), np.arange(len(x))
        return -0.5 * f * (1.0 - f) * (values[k, j + 1] - 2.0 * values[k, j] + values[k, j - 1])

    N, duty = np.asarray(N_rpm, float), np.asarray(duty_pct, float)
    by_speed = np.column_stack([steady.boost(np.full(N.size, n), duty) for n in steady.N_rpm])
    return along(duty, steady.duty_pct, steady.rows_at(N)) + along(N, steady.N_rpm, by_speed)


def record_scale(t_s, measured_kPa, model_kPa, open_kPa, block_s):
    """The record's duty-boost sensitivity over the model's less one, and its standard error.

    Least squares of measured - model boost on model - open-wastegate boost (kPa), over block_s (s) means, without
    the blocks beyond OUTLIER_MAD of a Theil-Sen line; (0, inf) where the duty's share does not vary.
    """
    block = np.unique(np.floor(np.asarray(t_s) / block_s), return_inverse=True)[1]
    n = np.bincount(block)
    r = np.bincount(block, weights=measured_kPa - model_kPa) / n
    x = np.bincount(block, weights=model_kPa - open_kPa) / n
    i, j = np.triu_indices(x.size, 1)
    apart = x[j] != x[i]
    if x.size < 4 or not apart.any():
        return 0.0, np.inf
    slope = float(np.median((r[j] - r[i])[apart] / (x[j] - x[i])[apart]))
    residual = r - slope * x
    residual -= np.median(residual)
    keep = np.abs(residual) <= OUTLIER_MAD * 1.4826 * max(float(np.median(np.abs(residual))), 1e-9)
    dx = x[keep] - x[keep].mean()
    sxx = float(np.dot(dx, dx))
    if keep.sum() < 4 or sxx <= 0.0:
        return 0.0, np.inf
    scale = float(np.dot(dx, r[keep])) / sxx
    residual = r[keep] - r[keep].mean() - scale * dx
    return scale, float(np.sqrt(np.dot(residual, residual) / (keep.sum() - 2) / sxx))
