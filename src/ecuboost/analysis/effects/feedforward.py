"""The feedforward_error effect: in closed-loop data the feedback (mainly the integrator) settles away from zero.

error_pct per speed = feedforward duty minus the duty that holds the reference = -mean(wg_dc - u_ff) at steady state.
"""

import numpy as np

from ecuboost.analysis.effects import Effect, Finding, register
from ecuboost.analysis.submodels import steady_segments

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


@register
class FeedforwardError(Effect):
    """Feedforward duty error error_pct (% duty) per speed (rpm) of the calibration's feedforward map."""

    name = "feedforward_error"
    signals = ("u_fb",)
    DRAW_SPEEDS_RPM = (2500.0, 3500.0, 4500.0)
    """Speeds (rpm, rows of the default feedforward map) the tests hide an error at."""

    def estimate(self, sub, model):
        """Minus the mean steady feedback share per steady speed on the training split."""
        d = sub.data
        if sub.train.sum() < 10:
            return None
        speeds = speed_groups(d["N"], sub.train)
        errors = []
        for N in speeds:
            near = sub.train & (np.abs(d["N"] - N) <= 50.0)
            errors.append(-float(np.mean(d["u_fb"][near])))
        after = model.replace(ff_error=(np.array(speeds), np.array(errors)))
        per_speed = {f"{N:.0f}": e for N, e in zip(speeds, errors)}
        large = max(abs(e) for e in errors) >= MIN_ERROR_PCT
        evidence = {"steady_samples": int(sub.train.sum()), "duty_correction_pct": {k: -v for k, v in per_speed.items()}}
        return Finding(self.name, sub.signal, {"error_pct": per_speed}, after, evidence, large)

    def draw(self, rng, nominal):
        """A duty error of 3-8 % either way at each of DRAW_SPEEDS_RPM."""
        return {"error_pct": {N: float(rng.choice((-1.0, 1.0)) * rng.uniform(3.0, 8.0)) for N in self.DRAW_SPEEDS_RPM}}

    def matches(self, truth, parameters, fs_hz):
        """Every hidden speed reported, each error within 1 % duty."""
        hidden = {f"{N:.0f}": error for N, error in truth["error_pct"].items()}
        return set(parameters["error_pct"]) == set(hidden) and all(
            abs(parameters["error_pct"][N] - hidden[N]) <= 1.0 for N in hidden)
