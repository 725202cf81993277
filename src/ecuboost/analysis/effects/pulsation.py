"""The aliased_pulsation effect: exhaust-valve pulsation at N/30 Hz seen at its alias (section 2.2.1)."""

import numpy as np
from scipy.signal import welch

from ecuboost.analysis.compare import pulsation_phase
from ecuboost.analysis.effects import Finding

KEYS = {"p_wg": "p_wg_pulsation_ab", "wg_pos": "pulsation_ab"}
"""Model key holding the pulsation coefficients of each signal."""


def alias_hz(f_hz, fs_hz):
    """Frequency (Hz) at which f_hz appears when sampled at fs_hz without anti-alias filter."""
    return float(np.abs(f_hz - fs_hz * np.round(f_hz / fs_hz)))


def spectral_peak_ratio(residual, fs_hz, apparent_hz):
    """Welch power of ``residual`` at apparent_hz over the median power of the spectrum (1 = no peak)."""
    nper = int(min(residual.size, 4 * fs_hz))
    f, p = welch(residual - residual.mean(), fs=fs_hz, nperseg=nper)
    i = int(np.argmin(np.abs(f - apparent_hz)))
    return float(p[max(i - 1, 0): i + 2].max() / np.median(p))


def aliased_pulsation(sub, params):
    """Amplitude (signal units) of a pulsation at N/30 Hz in the residual, by regression on its phase."""
    d = sub.data
    if "N" not in d or sub.signal not in KEYS:
        return None
    key = KEYS[sub.signal]
    base = dict(params, **{key: (0.0, 0.0)})
    r = sub.residual(base)
    phase = pulsation_phase(d["t"], d["N"])
    design = np.column_stack([np.sin(phase), np.cos(phase), np.ones(phase.size)])
    coef, *_ = np.linalg.lstsq(design[sub.train], r[sub.train], rcond=None)
    a, b = float(coef[0]), float(coef[1])
    after = dict(params, **{key: (a, b)})
    N_med = float(np.median(d["N"]))
    true_hz = N_med / 30.0
    apparent = alias_hz(true_hz, d.fs_hz)
    longest = _longest_steady(d["N"])
    evidence = {"spectral_peak_ratio": spectral_peak_ratio(r[longest], d.fs_hz, alias_hz(np.median(d["N"][longest]) / 30.0, d.fs_hz)),
                "amplitude": float(np.hypot(a, b))}
    parameters = {"apparent_hz": apparent, "true_hz": true_hz, "amplitude": float(np.hypot(a, b)),
                  "at_N_rpm": N_med}
    return Finding("aliased_pulsation", sub.signal, parameters, after, evidence, np.hypot(a, b) >= 0.3)


def _longest_steady(N_rpm, tol_rpm=20.0):
    """Slice of the longest run of samples whose speed stays within tol_rpm (rpm) of its first sample."""
    best, start = (0, 1), 0
    for i in np.flatnonzero(np.abs(np.diff(N_rpm)) > tol_rpm) + 1:
        if i - start > best[1] - best[0]:
            best = (start, i)
        start = i
    if N_rpm.size - start > best[1] - best[0]:
        best = (start, N_rpm.size)
    return slice(*best)
