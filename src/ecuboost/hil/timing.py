"""Tick timing statistics: lateness of each periodic call against its deadline t0 + k·Ts, bus input per slot."""

import numpy as np

PERCENTILES = (50, 99, 99.9)
"""Percentiles reported of jitter and latency samples; keys say them as p50, p99, p99.9."""


def missed_slots(late_s, period_s) -> int:
    """Return the whole periods (s) a call ``late_s`` (s) late has overrun."""
    return int(late_s // period_s) if late_s >= period_s else 0


def distribution(samples_s, prefix) -> dict:
    """Return the p50, p99, p99.9 and max (ms) of samples (s) under ``prefix``; None for none."""
    values = np.asarray(samples_s, dtype=np.float64) * 1e3
    keys = [f"{prefix}_p{p:g}_ms" for p in PERCENTILES] + [f"{prefix}_max_ms"]
    if values.size == 0:
        return dict.fromkeys(keys)
    figures = [*np.percentile(values, PERCENTILES), values.max()]
    return {key: float(value) for key, value in zip(keys, figures)}


class TickStats:
    """Lateness samples (s) of periodic calls and the deadline misses they imply."""

    def __init__(self, period_s):
        self.period_s = period_s
        self.late_s = []
        self.deadline_misses = 0

    def record(self, late_s) -> None:
        """Record one call ``late_s`` (s) after its deadline; whole periods overrun are misses."""
        self.late_s.append(late_s)
        self.deadline_misses += missed_slots(late_s, self.period_s)

    def summary(self) -> dict:
        """Return tick count, jitter p50/p99/p99.9/max (ms) and deadline misses."""
        return {"ticks": len(self.late_s), **distribution(self.late_s, "jitter"),
                "deadline_misses": self.deadline_misses}


def latency_summary(samples_s) -> dict:
    """Return count and p50/p99/p99.9/max (ms) of round-trip latency samples (s)."""
    return {"latency_samples": len(samples_s), **distribution(samples_s, "latency")}


class InputCounts:
    """Bus input of a real-time peer: frames per slot, slots whose budget ran out, due ticks that went
    ahead of waiting frames.
    """

    def __init__(self):
        self.frames = 0
        self.slots = 0
        self.limited_slots = 0
        self.late_limited_slots = 0
        self.most_in_a_slot = 0
        self.realtime = {}

    def record_slot(self, frames) -> None:
        """Record one slot in which ``frames`` frames were handled before its tick."""
        self.frames += frames
        self.slots += 1
        self.most_in_a_slot = max(self.most_in_a_slot, frames)

    def record_limited(self) -> None:
        """Record a slot whose frame budget ran out."""
        self.limited_slots += 1

    def record_late_limited(self) -> None:
        """Record a due tick that went ahead of waiting frames."""
        self.late_limited_slots += 1

    def summary(self) -> dict:
        """Return the input counters and the real-time scheduling granted."""
        return {"input_frames": self.frames, "input_limited_slots": self.limited_slots,
                "input_late_limited_slots": self.late_limited_slots,
                "input_most_per_slot": self.most_in_a_slot, **self.realtime}
