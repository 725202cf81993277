"""The submodel base: one measured output predicted from the data's inputs, its masks, folds and fit."""

import copy
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

MIN_FIT_SHARE = 0.05
"""Least share of a fit's sse kept when the logged inputs' expected noise share is taken off."""


@dataclass
class Submodel:
    """One submodel: output and input columns, data, scheme; masks ``usable``, ``train`` and ``heldout``."""

    SETTLE_S = 1.0
    """Seconds after the start of every record but the first left out (filters settle after the joint)."""
    empirical = False
    """True for an empirical fallback (analysis.fallback): only the effects it can carry are tried on it."""

    name: str
    signal: str
    inputs: tuple
    data: object
    scheme: object
    nominal: object = None
    """The model with the free parameters fitted, against which an effect's size is judged."""

    def __post_init__(self):
        """Usable, training and held-out masks."""
        self.usable = self.data.valid & self.restriction()
        self.train = self.scheme.fit & self.usable
        self.heldout = self.scheme.heldout & self.usable

    def restriction(self):
        """All but the first SETTLE_S of each record after the first."""
        joint = self.data.since_record_start() < self.SETTLE_S
        joint[: self.data.records()[0].stop] = False
        return ~joint

    @property
    def through(self):
        """Signals the path passes (their effects show here)."""
        return (self.signal,)

    def view(self, train, heldout):
        """Fitted on ``train``, judged on ``heldout`` (usable only)."""
        out = copy.copy(self)
        out.train, out.heldout = train & self.usable, heldout & self.usable
        return out

    def folds(self):
        """The folds as views."""
        return [self.view(train, heldout) for train, heldout in self.scheme.folds]

    def residual(self, model):
        """Measured minus predicted (output units)."""
        return self.data[self.signal] - self.predict(model)

    def free_parameters(self, model):
        """(names, start, lower, upper) of the free fields (none here)."""
        return (), [], [], []

    def fit_residual(self, model, mask):
        """Residual on ``mask`` (output units) scaled to sum of squares net_sse."""
        r = self.residual(model)[mask]
        sse = float(np.dot(r, r))
        net = self.net_sse(model, sse, mask)
        return r if net == sse else r * np.sqrt(net / sse)

    def net_sse(self, model, sse, mask):
        """sse less the inputs' noise share, at least MIN_FIT_SHARE of it (errors in variables)."""
        if sse <= 0.0:
            return sse
        noise = self.input_noise_sse(model, mask)
        return sse if noise <= 0.0 else sse * max(1.0 - noise / sse, MIN_FIT_SHARE)

    def input_noise_sse(self, model, mask):
        """Expected sse share on ``mask`` from the inputs' noise (output units^2)."""
        noise = self.input_noise(model)
        return 0.0 if noise is None else float(np.sum(noise[mask]))

    def input_noise(self, model):
        """Expected squared error per sample from the inputs' noise, or None."""
        return None

    def fit_error(self, model):
        """Training sum of squares of fit_residual."""
        r = self.fit_residual(model, self.train)
        return float(np.dot(r, r))

    def input_resolution(self):
        """Offset (signal units) from reconstructing inputs between samples: none."""
        return 0.0

    def fit_free(self, model):
        """Refit the free parameters."""
        names, x0, lower, upper = self.free_parameters(model)
        return self.fit(model, names, x0, lower, upper) if names else model

    def fit(self, model, names, x0, lower, upper, tolerance=1e-8):
        """Least-squares ``names`` within bounds on the training split to relative ``tolerance``."""
        def resid(x):
            """Training residual at x."""
            return self.fit_residual(model.replace(**dict(zip(names, x))), self.train)

        x0 = np.clip(np.asarray(x0, dtype=float), np.asarray(lower) + 1e-9, np.asarray(upper) - 1e-9)
        result = least_squares(resid, x0, bounds=(lower, upper), diff_step=1e-3, max_nfev=60, ftol=tolerance,
                               xtol=tolerance, gtol=tolerance)
        return model.replace(**{n: float(v) for n, v in zip(names, result.x)})
