"""Empirical fallback of a path its nominal structure cannot describe (``model_structure``).

A piecewise-linear map of the driving input (hats at KNOTS quantiles), slopes in the other inputs, through a
lag tau_s; refitted per model, so delay, play and pulsation are judged on it within the training range.
"""

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

from ecuboost.analysis import series
from ecuboost.analysis.submodel import Submodel
from ecuboost.analysis.sensing import pulsation_term, sensor_lag, unmeasured

KNOTS = 8
"""Knots of the static map (quantiles of the driving input)."""
MAX_TAU_S = 3.0
"""Longest time constant (s) of the fallback's first-order dynamics."""
ALTERNATIONS = 4
"""Rounds of map and lag fits."""
HALF_BLOCKS = 12
"""Alternating blocks (at least 2 s) of the training samples that choose whether slopes change along the map."""


RIDGE = 1e-4
"""Ridge weight relative to the normal matrix's mean diagonal (keeps barely reached hats finite)."""


def varies(x):
    """Whether x changes by more than its rounding (a constant logged column does not enter the map)."""
    return float(np.ptp(x)) > 1e-6 * max(1.0, float(np.max(np.abs(x))))


def ridge_solve(G, y):
    """Least-squares coefficients of y on the columns of G with a RIDGE term."""
    A = G.T @ G
    A[np.diag_indices_from(A)] += RIDGE * max(float(np.mean(np.diag(A))), 1e-12)
    return np.linalg.solve(A, G.T @ y)


@dataclass
class EmpiricalModel(Submodel):
    """Fallback of ``path``: map of its first input, linear in the others, first-order lag."""

    empirical = True
    path: object = None
    tau_s: float = 0.0
    """Time constant (s) found last: where the next search starts."""
    slopes: str = "per_knot"
    """Slopes in the other inputs along the map: "none", "linear" or "per_knot" (fallback_of chooses)."""

    def __post_init__(self):
        """Masks as the path's; knots from the driving input."""
        super().__post_init__()
        u = self.data[self.inputs[0]][self.usable]
        self.knots = np.unique(np.quantile(u, np.linspace(0.0, 1.0, KNOTS)))
        self.others = [n for n in self.inputs[1:] if varies(self.data[n][self.usable])]
        self.heldout = self.heldout & self.within(self.train)

    def within(self, train):
        """Samples whose varying inputs lie in their ``train`` range (the map does not extrapolate)."""
        inside = np.full(len(self.data), bool(train.any()))
        if not train.any():
            return inside
        for name in (self.inputs[0], *self.others):
            x = self.data[name]
            inside &= (x >= x[train].min()) & (x <= x[train].max())
        return inside

    def view(self, train, heldout):
        """Fitted on ``train``, judged on ``heldout`` within range."""
        out = super().view(train, heldout)
        out.heldout = out.heldout & self.within(out.train)
        return out

    def restriction(self):
        """The path's usable samples."""
        return self.path.restriction()

    @property
    def through(self):
        """The signals the path passes."""
        return self.path.through

    def drive(self, model):
        """Driving input as the path sees it: duty (%) through play and delay, or a pressure (kPa) less its sensor."""
        d, name = self.data, self.inputs[0]
        if name == "wg_dc":
            u = series.play(d[name], model.hysteresis_pct) if model.hysteresis_pct > 0.0 else d[name]
            return series.delayed(d["t"], u, model.delay_s)
        return unmeasured(model, name, d)

    def features(self, model):
        """Map columns: hats, other inputs standardised, times the driver ("linear") or each hat ("per_knot")."""
        u = self.drive(model)
        eye = np.eye(self.knots.size)
        hats = [np.interp(u, self.knots, eye[j]) for j in range(self.knots.size)] if self.knots.size > 1 else [
            np.ones(u.size)]
        columns = list(hats)
        for name in self.others:
            x = self.data[name]
            z = (x - x[self.usable].mean()) / x[self.usable].std()
            if self.slopes == "per_knot":
                columns += [h * z for h in hats]
            else:
                columns += [z] if self.slopes == "none" or self.knots.size < 2 else [
                    z, z * (u - self.knots[0]) / np.ptp(self.knots)]
        return np.column_stack(columns)

    def target(self, model):
        """Measured output less the pulsation (signal units)."""
        return self.data[self.signal] - pulsation_term(self.data, model.sensor(self.signal).pulsation)

    def fitted(self, model, rows=None):
        """(lagged features, coefficients, tau_s s): map by least squares and lag by bounded search, alternated."""
        F, y = self.features(model), self.target(model)
        t, rows = self.data["t"], self.train if rows is None else rows
        tau = self.tau_s
        for _ in range(ALTERNATIONS):
            G = np.column_stack([sensor_lag(t, c, tau) for c in F.T])
            coef = ridge_solve(G[rows], y[rows])
            static = F @ coef

            def sse(tau_s):
                """Training SSE of the map's output through a lag tau_s (s)."""
                r = (y - sensor_lag(t, static, tau_s))[rows]
                return float(np.dot(r, r))

            best = minimize_scalar(sse, bounds=(0.0, MAX_TAU_S), method="bounded", options={"xatol": 1e-3})
            tau = float(best.x) if best.fun <= sse(0.0) else 0.0
        G = np.column_stack([sensor_lag(t, c, tau) for c in F.T])
        coef = ridge_solve(G[rows], y[rows])
        self.tau_s = tau
        return G, coef, tau

    def unsensed(self, model):
        """Output before the pulsation (signal units)."""
        G, coef, _ = self.fitted(model)
        return G @ coef

    def predict(self, model):
        """Map through its lag plus pulsation."""
        return self.unsensed(model) + pulsation_term(self.data, model.sensor(self.signal).pulsation)

    def describe(self, model):
        """Driving input, knots and map values, slopes per std at each knot, tau_s (s)."""
        _, coef, tau = self.fitted(model)
        k = self.knots.size if self.knots.size > 1 else 1
        width = {"none": 1, "linear": 2, "per_knot": k}[self.slopes]
        slopes = {name: coef[k + width * i: k + width * (i + 1)].tolist() for i, name in enumerate(self.others)}
        return {"driver": self.inputs[0], "knots": self.knots.tolist(), "map": coef[:k].tolist(),
                "slope_per_std": slopes, "slopes": self.slopes, "tau_s": tau}


def fallback_of(sub, model):
    """Fallback of ``sub`` with the slopes of least error on alternating training half-blocks."""
    fallback = EmpiricalModel(sub.name, sub.signal, sub.inputs, sub.data, sub.scheme, path=sub)
    if not fallback.others:
        return fallback
    t = sub.data["t"]
    block = np.floor((t - t[0]) / max(2.0, float(t[-1] - t[0]) / HALF_BLOCKS)).astype(np.int64)
    halves = (fallback.train & (block % 2 == 0), fallback.train & (block % 2 == 1))
    errors = {}
    for slopes in ("none", "linear", "per_knot"):
        fallback.slopes, sse = slopes, 0.0
        for fit_on, judge_on in (halves, halves[::-1]):
            G, coef, _ = fallback.fitted(model, fit_on)
            r = (fallback.target(model) - G @ coef)[judge_on]
            sse += float(np.dot(r, r))
        errors[slopes] = sse
    fallback.slopes = min(errors, key=errors.get)
    return fallback
