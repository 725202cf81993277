"""The black-box baseline a fit must beat: thesis eq. 3.2's second-order model with dead time per speed band.

Per band p_ic = y0 + slope (N - N_band) + K x (kPa), x the unit response to the duty.
"""

import numpy as np
from scipy.optimize import least_squares
from scipy.signal import lfilter, lfilter_zi

from ecuboost.tuning.identify import PARAMETERS

BAND_RPM = 1000.0
"""Width of a speed band (rpm)."""
MIN_BAND_S = 1.0
"""Training samples (s) a band needs; thinner bands join their neighbour."""
LOWER = np.array([-np.inf, -0.05, -5.0, 0.1, 0.02, 0.0])
UPPER = np.array([np.inf, 0.05, 5.0, 3.0, 5.0, 1.0])
"""Bounds of (y0 kPa, slope kPa/rpm, K kPa/%, zeta, T s, delay s): a band fitted on few samples stays physical."""


def tustin(zeta, T_s, dt_s):
    """(b, a) of 1/(T^2 s^2 + 2 T zeta s + 1) by Tustin at dt_s (s)."""
    c = 2.0 * T_s / dt_s
    a = np.array([c * c + 2.0 * zeta * c + 1.0, 2.0 - 2.0 * c * c, c * c - 2.0 * zeta * c + 1.0])
    return np.array([1.0, 2.0, 1.0]) / a[0], a / a[0]


def unit_response(data, zeta, T_s, delay_s):
    """Unit-gain response with dead time (s) to the duty minus its mean (%), per record."""
    b, a = tustin(zeta, T_s, 1.0 / data.fs_hz)
    u = data["wg_dc"] - float(np.mean(data["wg_dc"]))
    x = np.empty(len(data))
    for part in data.records():
        rows = slice(part.start, part.stop)
        t = data["t"][rows]
        shifted = np.interp(t - delay_s, t, u[rows])
        x[rows], _ = lfilter(b, a, shifted, zi=lfilter_zi(b, a) * shifted[0])
    return x


def band_edges(N_rpm, fs_hz):
    """Speed band edges (rpm), each band holding MIN_BAND_S of training."""
    lo, hi = float(np.min(N_rpm)), float(np.max(N_rpm))
    first, last = np.floor(lo / BAND_RPM), np.floor(hi / BAND_RPM) + 1.0
    edges = list(BAND_RPM * np.arange(first, last + 0.5))
    while len(edges) > 2:
        counts = np.histogram(N_rpm, bins=edges)[0]
        thin = int(np.argmin(counts))
        if counts[thin] >= MIN_BAND_S * fs_hz:
            break
        del edges[thin + 1 if thin + 1 < len(edges) - 1 else thin]
    return np.array(edges)


class Baseline:
    """Per-band models of p_ic (kPa) on the duty (%)."""

    def __init__(self, data, train):
        """Fit every band."""
        self.data = data
        N = data["N"]
        self.edges = band_edges(N[train], data.fs_hz)
        self.centres = 0.5 * (self.edges[:-1] + self.edges[1:])
        band = self.band_of(N)
        self.models = [self._fit_band(train & (band == k), self.centres[k]) for k in range(self.centres.size)]

    def band_of(self, N_rpm):
        """Band of each speed (rpm), the nearest outside them."""
        return np.clip(np.searchsorted(self.edges, N_rpm, side="right") - 1, 0, self.centres.size - 1)

    def _band_output(self, p, centre):
        """p_ic (kPa) of one band's model p."""
        return p[0] + p[1] * (self.data["N"] - centre) + p[2] * unit_response(self.data, p[3], p[4], p[5])

    def _fit_band(self, rows, centre):
        """Least squares of one band."""
        y = self.data["p_ic"]
        if not rows.any():
            return np.array([float(np.mean(y)), 0.0, 0.0, 1.0, 0.2, 0.0])
        x0 = np.array([float(np.mean(y[rows])), 0.0, 0.5, 1.0, 0.3, 0.1])
        sol = least_squares(lambda p: self._band_output(p, centre)[rows] - y[rows], x0, bounds=(LOWER, UPPER),
                            x_scale=np.array([10.0, 0.01, 0.5, 0.5, 0.3, 0.1]), max_nfev=60)
        return sol.x

    def predict(self):
        """Predicted p_ic (kPa)."""
        band = self.band_of(self.data["N"])
        out = np.empty(len(self.data))
        for k, (p, centre) in enumerate(zip(self.models, self.centres)):
            rows = band == k
            if rows.any():
                out[rows] = self._band_output(p, centre)[rows]
        return out

    def describe(self):
        """The fitted bands (rpm, kPa, kPa/rpm, kPa/%, s)."""
        return [dict(band_rpm=[float(self.edges[k]), float(self.edges[k + 1])], y0_kPa=float(p[0]),
                     slope_kPa_per_rpm=float(p[1]), **{name: float(v) for name, v in zip(PARAMETERS, p[2:])})
                for k, p in enumerate(self.models)]
