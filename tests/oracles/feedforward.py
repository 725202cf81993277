"""Oracle of the feedforward_error effect."""

from ecuboost.analysis.effects import feedforward
from oracles import Oracle


class FeedforwardError(Oracle):
    """What the tests hide of ``feedforward_error`` and how close an estimate must come."""

    name = feedforward.FeedforwardError.name

    DRAW_SPEEDS_RPM = (2500.0, 3500.0, 4500.0)
    """Rows of the default feedforward map (rpm) the tests hide an error at."""

    def draw(self, rng, nominal, speeds=DRAW_SPEEDS_RPM, magnitude_pct=(3.0, 8.0), smooth=False):
        """A duty correction of magnitude_pct (%) at each of ``speeds`` (rpm), the same at every p_ref.

        Each speed draws its own sign, or (``smooth``) one sign and level for all, varied by up to 0.5 %.
        """
        if not smooth:
            return {"correction_pct": {float(N): -float(rng.choice((-1.0, 1.0)) * rng.uniform(*magnitude_pct))
                                       for N in speeds}}
        sign, level = float(rng.choice((-1.0, 1.0))), float(rng.uniform(*magnitude_pct))
        return {"correction_pct": {float(N): sign * (level + float(rng.uniform(-0.5, 0.5))) for N in speeds}}

    def matches(self, truth, parameters, fs_hz):
        """The speeds the data cover (truth 'covered_rpm', default all hidden) have supported bins; each within the truth's
        'tolerance_pct' (default 1 % duty)."""
        hidden, tolerance = truth["correction_pct"], truth.get("tolerance_pct", 1.0)
        supported = [b for b in parameters["bins"] if b["supported"]]
        covered = {b["N_rpm"] for b in supported}
        return bool(supported) and set(truth.get("covered_rpm", hidden)) <= covered and all(
            abs(b["correction_pct"] - hidden.get(b["N_rpm"], 0.0)) <= tolerance for b in supported)
