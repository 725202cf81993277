"""The feedforward_error effect: in closed-loop data the feedback (mainly the integrator) settles away from zero.

error_pct per speed = feedforward duty minus the duty that holds the reference = -mean(wg_dc - u_ff) at steady state.
"""

import numpy as np

from ecuboost.analysis.compare import steady_segments
from ecuboost.analysis.effects import Finding

MIN_ERROR_PCT = 1.0
"""Smallest feedforward error (% duty) at any speed that counts."""


def speed_groups(N_rpm, mask, tol_rpm=50.0):
    """Median speed (rpm) of each steady speed segment with masked samples, merged when within tol_rpm."""
    segment = steady_segments(N_rpm)
    speeds = sorted(float(np.median(N_rpm[(segment == s) & mask])) for s in np.unique(segment[mask]))
    groups = []
    for N in speeds:
        if groups and N - groups[-1][-1] <= tol_rpm:
            groups[-1].append(N)
        else:
            groups.append([N])
    return [float(np.mean(g)) for g in groups]


def feedforward_error(sub, params):
    """Feedforward duty error (%) per speed: minus the mean steady feedback share on the training split."""
    d = sub.data
    if sub.train.sum() < 10:
        return None
    speeds = speed_groups(d["N"], sub.train)
    errors = []
    for N in speeds:
        near = sub.train & (np.abs(d["N"] - N) <= 50.0)
        errors.append(-float(np.mean(d["u_fb"][near])))
    after = dict(params, ff_error=(np.array(speeds), np.array(errors)))
    per_speed = {f"{N:.0f}": e for N, e in zip(speeds, errors)}
    large = max(abs(e) for e in errors) >= MIN_ERROR_PCT
    evidence = {"steady_samples": int(sub.train.sum()), "duty_correction_pct": {k: -v for k, v in per_speed.items()}}
    return Finding("feedforward_error", sub.signal, {"error_pct": per_speed}, after, evidence, large)
