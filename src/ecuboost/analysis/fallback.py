"""Empirical fallback of a path whose nominal structure cannot describe the data (``model_structure``).

The path's output is a static piecewise-linear map of its driving input (hat functions at KNOTS quantiles of
the input over the usable samples) whose slope in each other varying input changes along the same hats (so
p_bc + (p_ac - p_bc) s(u) is one such map), seen through a first-order lag of time constant tau_s. The map and
tau_s are refitted on the training samples for every model the fallback predicts with (linear least squares,
tau_s by a bounded scalar search: both profiled out), so the effects a fallback can carry (transport delay and
play on the duty, an aliased pulsation on the output) are estimated and judged on it as on a nominal path.
"""

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

from ecuboost.analysis import series
from ecuboost.analysis.submodels import Submodel, pulsation_term, sensor_lag, unmeasured

KNOTS = 8
"""Knots of the static map (quantiles of the driving input)."""
MAX_TAU_S = 3.0
"""Longest time constant (s) of the fallback's first-order dynamics."""
ALTERNATIONS = 3
"""Rounds of map and lag fits."""


@dataclass
class EmpiricalModel(Submodel):
    """Fallback of the submodel ``path``: static map of its first input, linear in the others, first-order lag."""

    empirical = True
    path: object = None
    tau_s: float = 0.0
    """Time constant (s) found last: where the next search starts."""

    def __post_init__(self):
        """Masks as the path's; the knots of the map from the driving input."""
        super().__post_init__()
        u = self.data[self.inputs[0]][self.usable]
        self.knots = np.unique(np.quantile(u, np.linspace(0.0, 1.0, KNOTS)))
        self.others = [n for n in self.inputs[1:] if np.std(self.data[n][self.usable]) > 0.0]

    def restriction(self):
        """The path's usable samples."""
        return self.path.restriction()

    @property
    def through(self):
        """The signals the path passes."""
        return self.path.through

    def drive(self, model):
        """The driving input as the path sees it: the duty (%) through the model's play and delay, a pressure (kPa)
        as measured less its sensor's terms."""
        d, name = self.data, self.inputs[0]
        if name == "wg_dc":
            u = series.play(d[name], model.hysteresis_pct) if model.hysteresis_pct > 0.0 else d[name]
            return series.delayed(d["t"], u, model.delay_s)
        return unmeasured(model, name, d)

    def features(self, model):
        """Columns of the map: hats on the driving input, and each hat times each other input (standardised)."""
        u = self.drive(model)
        eye = np.eye(self.knots.size)
        hats = [np.interp(u, self.knots, eye[j]) for j in range(self.knots.size)] if self.knots.size > 1 else [
            np.ones(u.size)]
        columns = list(hats)
        for name in self.others:
            x = self.data[name]
            z = (x - x[self.usable].mean()) / x[self.usable].std()
            columns += [h * z for h in hats]
        return np.column_stack(columns)

    def target(self, model):
        """The measured output less the model's pulsation on it (signal units)."""
        return self.data[self.signal] - pulsation_term(self.data, model.sensor(self.signal).pulsation)

    def fitted(self, model):
        """(lagged features, coefficients, tau_s s) of least training error for ``model``: the map by linear least
        squares and the lag by a bounded search on the map's output, alternated ALTERNATIONS times from the last
        time constant found."""
        F, y = self.features(model), self.target(model)
        t, rows = self.data["t"], self.train
        tau = self.tau_s
        for _ in range(ALTERNATIONS):
            G = np.column_stack([sensor_lag(t, c, tau) for c in F.T])
            coef, *_ = np.linalg.lstsq(G[rows], y[rows], rcond=None)
            static = F @ coef

            def sse(tau_s):
                """Training SSE of the map's output through a lag tau_s (s)."""
                r = (y - sensor_lag(t, static, tau_s))[rows]
                return float(np.dot(r, r))

            best = minimize_scalar(sse, bounds=(0.0, MAX_TAU_S), method="bounded", options={"xatol": 1e-3})
            tau = float(best.x) if best.fun <= sse(0.0) else 0.0
        G = np.column_stack([sensor_lag(t, c, tau) for c in F.T])
        coef, *_ = np.linalg.lstsq(G[rows], y[rows], rcond=None)
        self.tau_s = tau
        return G, coef, tau

    def unsensed(self, model):
        """The fallback's output (signal units) before the pulsation, map and lag fitted on the training samples."""
        G, coef, _ = self.fitted(model)
        return G @ coef

    def predict(self, model):
        """Predicted measured output: the map through its lag, plus the model's pulsation on the output."""
        return self.unsensed(model) + pulsation_term(self.data, model.sensor(self.signal).pulsation)

    def describe(self, model):
        """The fitted fallback: driving input, knots and map values at them, per other input the slope (per standard
        deviation) at each knot, tau_s (s)."""
        _, coef, tau = self.fitted(model)
        k = self.knots.size if self.knots.size > 1 else 1
        slopes = {name: coef[k * (i + 1): k * (i + 2)].tolist() for i, name in enumerate(self.others)}
        return {"driver": self.inputs[0], "knots": self.knots.tolist(), "map": coef[:k].tolist(),
                "slope_per_std": slopes, "tau_s": tau}


def fallback_of(sub):
    """The empirical fallback of submodel ``sub`` (same data, scheme and usable samples)."""
    return EmpiricalModel(sub.name, sub.signal, sub.inputs, sub.data, sub.scheme, path=sub)
