"""The static feedforward map (thesis 3.1) from steady duty sweeps: the duty holding each p_ref at each N."""

import math

import numpy as np

from ecuboost.errors import ExperimentRejected

EDGE_FRACTION = 0.03
"""Active region edges: where boost is this fraction of its range from its lowest / highest level."""
MIN_RISE_KPA = 0.1
"""Sweep levels whose boost rises less than this over the previous kept level count as flat (kPa)."""


def _rising(duties_pct, boost_kPa, N_rpm):
    """(duty %, boost kPa) of the rising part of a sweep; reject one that never rises."""
    order = np.argsort(duties_pct)
    u, p = np.asarray(duties_pct, dtype=np.float64)[order], np.asarray(boost_kPa, dtype=np.float64)[order]
    if not np.all(np.isfinite(p)) or p[-1] - p[0] <= 1.0:
        raise ExperimentRejected(f"duty sweep at {N_rpm:.0f} rpm: boost does not rise with duty "
                                 f"({p[0]:.4g} kPa at {u[0]:.3g} %, {p[-1]:.4g} kPa at {u[-1]:.3g} %)")
    envelope = np.maximum.accumulate(p)
    start = int(np.flatnonzero(envelope <= envelope[0] + MIN_RISE_KPA)[-1])
    keep = [start]
    for k in range(start + 1, len(u)):
        if envelope[k] > envelope[keep[-1]] + MIN_RISE_KPA:
            keep.append(k)
    return u[keep], envelope[keep]


def active_region(duties_pct, boost_kPa, N_rpm=float("nan")):
    """Duty range (%) over which the steady boost rises."""
    u, p = _rising(duties_pct, boost_kPa, N_rpm)
    span = p[-1] - p[0]
    lo = float(np.interp(p[0] + EDGE_FRACTION * span, p, u))
    hi = float(np.interp(p[-1] - EDGE_FRACTION * span, p, u))
    return lo, hi


def duty_for_boost(duties_pct, boost_kPa, p_ref_kPa, N_rpm=float("nan")):
    """Steady duty (%) holding each ``p_ref_kPa``, clamped at the sweep's ends."""
    u, p = _rising(duties_pct, boost_kPa, N_rpm)
    return np.interp(p_ref_kPa, p, u)


def pressure_axis(boosts_kPa, step_kPa=10.0):
    """p_ref axis (kPa) on a ``step_kPa`` grid over all sweeps' boost."""
    lo = math.floor(min(float(np.min(b)) for b in boosts_kPa) / step_kPa) * step_kPa
    hi = math.ceil(max(float(np.max(b)) for b in boosts_kPa) / step_kPa) * step_kPa
    return np.arange(lo, hi + 0.5 * step_kPa, step_kPa)


def build_map(speeds_rpm, duties_pct, boosts_kPa, step_kPa=10.0):
    """(p_ref axis kPa, N axis rpm, duty rows %) from one sweep per speed."""
    p_ref = pressure_axis(boosts_kPa, step_kPa)
    rows = [duty_for_boost(u, p, p_ref, N) for N, u, p in zip(speeds_rpm, duties_pct, boosts_kPa)]
    return p_ref, np.asarray(speeds_rpm, dtype=np.float64), np.array(rows)
