"""Plant run conditions: ambient, step and warm-up."""

from dataclasses import dataclass


@dataclass(frozen=True)
class Conditions:
    """Ambient p (kPa) and T (K), step ``dt_s`` (s), settling ``warmup_s`` (s) before t = 0."""

    p_amb_kPa: float = 101.3
    T_amb_K: float = 298.0
    dt_s: float = 0.001
    warmup_s: float = 5.0
