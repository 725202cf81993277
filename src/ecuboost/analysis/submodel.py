"""The submodel base: one measured output predicted from the data's own inputs, its masks, folds and least-squares fit."""

import copy
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

MIN_FIT_SHARE = 0.05
"""Least share of a fit's sse kept when the logged inputs' expected noise share is taken off."""


@dataclass
class Submodel:
    """One submodel: name, measured output column, input columns, the data and its validation scheme.

    ``usable`` are the valid samples the submodel can be judged on; ``train`` the usable samples its
    estimates are fitted on and ``heldout`` the usable samples some fold of the scheme holds out.
    """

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
        """Usable, training and held-out masks from the data's validity, the restriction and the scheme."""
        self.usable = self.data.valid & self.restriction()
        self.train = self.scheme.fit & self.usable
        self.heldout = self.scheme.heldout & self.usable

    def restriction(self):
        """Samples the submodel can use: all but the first SETTLE_S of every record after the first."""
        joint = self.data.since_record_start() < self.SETTLE_S
        joint[: self.data.records()[0].stop] = False
        return ~joint

    @property
    def through(self):
        """Signals of the model the path passes (an effect on any of them can show in this submodel's output)."""
        return (self.signal,)

    def view(self, train, heldout):
        """The same submodel fitted on ``train`` and judged on ``heldout`` (both restricted to usable samples)."""
        out = copy.copy(self)
        out.train, out.heldout = train & self.usable, heldout & self.usable
        return out

    def folds(self):
        """The scheme's folds as views of this submodel."""
        return [self.view(train, heldout) for train, heldout in self.scheme.folds]

    def residual(self, model):
        """Measured minus predicted output over the whole record (output units)."""
        return self.data[self.signal] - self.predict(model)

    def free_parameters(self, model):
        """(names, start, lower, upper) of the model fields fitted with every estimate (none here)."""
        return (), [], [], []

    def fit_residual(self, model, mask):
        """The residual least squares fits on ``mask``: measured minus predicted output (output units), scaled so that
        its sum of squares is net_sse."""
        r = self.residual(model)[mask]
        sse = float(np.dot(r, r))
        net = self.net_sse(model, sse, mask)
        return r if net == sse else r * np.sqrt(net / sse)

    def net_sse(self, model, sse, mask):
        """The sse (output units squared) of ``model`` on ``mask`` less the share the noise of the logged inputs adds
        to it (input_noise_sse), at least MIN_FIT_SHARE of it: uncorrected, that share would pull a fit towards
        models that pass less of the noise (errors in variables)."""
        if sse <= 0.0:
            return sse
        noise = self.input_noise_sse(model, mask)
        return sse if noise <= 0.0 else sse * max(1.0 - noise / sse, MIN_FIT_SHARE)

    def input_noise_sse(self, model, mask):
        """Expected share (output units squared) of the sse on ``mask`` that the noise of the logged inputs adds."""
        noise = self.input_noise(model)
        return 0.0 if noise is None else float(np.sum(noise[mask]))

    def input_noise(self, model):
        """Expected share (output units squared) of every sample's squared error that the noise of the logged inputs
        adds, or None: none here."""
        return None

    def fit_error(self, model):
        """Sum of squares of the fitted residual on the training samples (output units squared)."""
        r = self.fit_residual(model, self.train)
        return float(np.dot(r, r))

    def input_resolution(self):
        """Offset (signal units) the reconstruction of the inputs between samples may produce: none, the inputs are
        the logged samples themselves."""
        return 0.0

    def fit_free(self, model):
        """Refit the free parameters on the training samples; return the model."""
        names, x0, lower, upper = self.free_parameters(model)
        return self.fit(model, names, x0, lower, upper) if names else model

    def fit(self, model, names, x0, lower, upper, tolerance=1e-8):
        """Least-squares model fields ``names`` (bounds lower..upper) on the training split, others held, to the relative
        ``tolerance`` (of the error and of the fields); return the model."""
        def resid(x):
            """Training residual with ``names`` set to x."""
            return self.fit_residual(model.replace(**dict(zip(names, x))), self.train)

        x0 = np.clip(np.asarray(x0, dtype=float), np.asarray(lower) + 1e-9, np.asarray(upper) - 1e-9)
        result = least_squares(resid, x0, bounds=(lower, upper), diff_step=1e-3, max_nfev=60, ftol=tolerance,
                               xtol=tolerance, gtol=tolerance)
        return model.replace(**{n: float(v) for n, v in zip(names, result.x)})
