"""Tick timing statistics: lateness of each periodic call against its deadline t0 + k·Ts."""

import numpy as np


def missed_slots(late_s, period_s) -> int:
    """Return how many whole periods (s) a call ``late_s`` (s) after its deadline has overrun."""
    return int(late_s // period_s) if late_s >= period_s else 0


class TickStats:
    """Lateness samples (s) of periodic calls and the deadline misses they imply."""

    def __init__(self, period_s):
        self.period_s = period_s
        self.late_s = []
        self.deadline_misses = 0

    def record(self, late_s) -> None:
        """Record one call ``late_s`` (s) after its deadline; overruns of whole periods are misses."""
        self.late_s.append(late_s)
        self.deadline_misses += missed_slots(late_s, self.period_s)

    def summary(self) -> dict:
        """Return tick count, jitter p50/p99/max (ms) and deadline misses."""
        late = np.asarray(self.late_s) * 1e3
        if late.size == 0:
            return {"ticks": 0, "jitter_p50_ms": None, "jitter_p99_ms": None, "jitter_max_ms": None,
                    "deadline_misses": self.deadline_misses}
        p50, p99 = np.percentile(late, [50, 99])
        return {"ticks": int(late.size), "jitter_p50_ms": float(p50), "jitter_p99_ms": float(p99),
                "jitter_max_ms": float(late.max()), "deadline_misses": self.deadline_misses}


def latency_summary(samples_s) -> dict:
    """Return count and p50/p99 (ms) of round-trip latency samples (s)."""
    lat = np.asarray(samples_s) * 1e3
    if lat.size == 0:
        return {"latency_samples": 0, "latency_p50_ms": None, "latency_p99_ms": None}
    p50, p99 = np.percentile(lat, [50, 99])
    return {"latency_samples": int(lat.size), "latency_p50_ms": float(p50), "latency_p99_ms": float(p99)}
