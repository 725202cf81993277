"""Reference-step metrics: overshoot (kPa), rise and settling time (s), residual oscillation."""

from dataclasses import asdict, dataclass

import numpy as np

SETTLE_BAND = 0.05
"""Settling band: ± this fraction of the reference step (at least MIN_BAND_KPA)."""
MIN_BAND_KPA = 1.0


@dataclass(frozen=True)
class StepMetrics:
    """One reference step's metrics (kPa, s; rise 10–90 %)."""

    overshoot_kPa: float
    rise_s: float
    settling_s: float
    steady_error_kPa: float
    tail_ptp_kPa: float
    iae_kPa_s: float
    oscillating: bool

    def to_dict(self):
        """Metrics as a dict."""
        return asdict(self)


def _first_crossing(t_s, progress, level):
    """First time (s) ``progress`` (0 → 1) reaches ``level``; NaN if never."""
    hit = np.flatnonzero(progress >= level)
    return float(t_s[hit[0]]) if hit.size else float("nan")


def step_metrics(t_s, y_kPa, t_step_s, r0_kPa, r1_kPa, tail_s=2.0) -> StepMetrics:
    """Metrics of ``y_kPa`` after step r0 → r1 (kPa) at ``t_step_s``; the record ends settled."""
    t_s, y_kPa = np.asarray(t_s, dtype=np.float64), np.asarray(y_kPa, dtype=np.float64)
    after = t_s >= t_step_s
    t, y = t_s[after] - t_step_s, y_kPa[after]
    step = r1_kPa - r0_kPa
    direction = 1.0 if step >= 0 else -1.0
    progress = (y - r0_kPa) / step
    band = max(SETTLE_BAND * abs(step), MIN_BAND_KPA)
    outside = np.flatnonzero(np.abs(y - r1_kPa) > band)
    settling = float(t[outside[-1] + 1]) if outside.size and outside[-1] + 1 < len(t) else (
        0.0 if not outside.size else float("nan"))
    tail = t >= t[-1] - tail_s
    tail_ptp = float(np.ptp(y[tail]))
    return StepMetrics(
        overshoot_kPa=max(float(np.max(direction * (y - r1_kPa))), 0.0),
        rise_s=_first_crossing(t, progress, 0.9) - _first_crossing(t, progress, 0.1),
        settling_s=settling,
        steady_error_kPa=float(np.mean(y[tail]) - r1_kPa),
        tail_ptp_kPa=tail_ptp,
        iae_kPa_s=float(np.trapezoid(np.abs(y - r1_kPa), t)),
        oscillating=bool(tail_ptp > band),
    )
