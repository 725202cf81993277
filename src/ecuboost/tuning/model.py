"""Thesis eq. 3.2's model ``G(s) = K / (T²s² + 2Tζs + 1)`` with a dead time, in normalised time x = t / T.

The printed eq. 3.2b has ``exp(-ζ t)``; correct is ``-ζ t / T`` (poles ``(-ζ ± i√(1-ζ²)) / T``).
"""

import math

import numpy as np
from scipy.optimize import brentq


def unit_step(x, zeta):
    """Unit step response of eq. 3.2a at ``x = t/T`` (0 for x < 0), stable for any ζ."""
    x = np.maximum(np.asarray(x, dtype=np.float64), 0.0)
    if zeta < 1.0:
        w = math.sqrt(1.0 - zeta * zeta)
        # sin(w x)/w written as x·sinc so that ζ → 1 joins the critically damped case smoothly
        decay = np.exp(-zeta * x) * (np.cos(w * x) + zeta * x * np.sinc(w * x / math.pi))
    else:
        w = math.sqrt(zeta * zeta - 1.0)
        slow, fast = np.exp((w - zeta) * x), np.exp(-(w + zeta) * x)
        sinh_over_w = x * np.exp(-zeta * x) if w < 1e-9 else (slow - fast) / (2.0 * w)
        decay = 0.5 * (slow + fast) + zeta * sinh_over_w
    return 1.0 - decay


def step_response(t_s, K, zeta, T_s, *, delay_s=0.0, du=1.0):
    """Response to a step ``du`` at t = 0 s."""
    return K * du * unit_step((np.asarray(t_s, dtype=np.float64) - delay_s) / T_s, zeta)


def overshoot(zeta):
    """Relative step overshoot at damping ``zeta``."""
    if zeta >= 1.0:
        return 0.0
    return math.exp(-math.pi * zeta / math.sqrt(1.0 - zeta * zeta))


def zeta_from_overshoot(fraction):
    """ζ of a relative overshoot ``fraction`` in (0, 1)."""
    log_m = math.log(fraction)
    return -log_m / math.sqrt(math.pi ** 2 + log_m ** 2)


def peak_time(zeta, T_s):
    """First peak time (s) ``π T / √(1-ζ²)``, ζ < 1."""
    return math.pi * T_s / math.sqrt(1.0 - zeta * zeta)


def crossing_time(level, zeta, T_s):
    """First time (s) the unit response reaches ``level``."""
    upper = peak_time(zeta, 1.0) if zeta < 1.0 else 1.0
    while unit_step(upper, zeta) < level:
        upper *= 2.0
    return T_s * brentq(lambda x: unit_step(x, zeta) - level, 0.0, upper, xtol=1e-12)


def settling_time(zeta, T_s, band=0.02):
    """Time (s) after which the unit response stays within ±``band``."""
    horizon = 10.0 / min(zeta, 1.0) + 10.0 * zeta
    x = np.linspace(0.0, horizon, 20001)
    outside = np.flatnonzero(np.abs(unit_step(x, zeta) - 1.0) > band)
    return T_s * (x[outside[-1] + 1] if outside.size else 0.0)
