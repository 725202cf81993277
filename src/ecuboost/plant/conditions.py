"""The conditions a plant runs in: ambient pressure and temperature, its step, and the warm-up before a run."""

from dataclasses import dataclass


@dataclass(frozen=True)
class Conditions:
    """Ambient pressure ``p_amb_kPa`` (kPa) and temperature ``T_amb_K`` (K), plant step ``dt_s`` (s), and the time
    ``warmup_s`` (s) the plant settles at the first inputs before t = 0."""

    p_amb_kPa: float = 101.3
    T_amb_K: float = 298.0
    dt_s: float = 0.001
    warmup_s: float = 5.0
