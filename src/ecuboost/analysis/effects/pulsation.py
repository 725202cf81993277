"""The aliased_pulsation effect: exhaust-valve pulsation at N/30 Hz seen at its alias (section 2.2.1)."""

import numpy as np
from scipy.signal import welch

from ecuboost.analysis.compare import pulsation_phase, steady_segments
from ecuboost.analysis.effects import Finding
from ecuboost.numeric.sensors import apparent_frequency_Hz, pulsation_frequency_Hz

KEYS = {"p_wg": "p_wg_pulsation_ab", "wg_pos": "pulsation_ab", "p_ic": "p_ic_pulsation_ab"}
"""Model key holding the pulsation coefficients of each signal."""


def spectral_peak_ratio(residual, fs_hz, apparent_hz):
    """Welch power of ``residual`` at apparent_hz over the median power of the spectrum (1 = no peak)."""
    nper = int(min(residual.size, 4 * fs_hz))
    f, p = welch(residual - residual.mean(), fs=fs_hz, nperseg=nper)
    i = int(np.argmin(np.abs(f - apparent_hz)))
    return float(p[max(i - 1, 0): i + 2].max() / np.median(p))


def aliased_pulsation(sub, params):
    """Amplitude (signal units) of a pulsation at N/30 Hz in the residual: regression on its phase per steady segment."""
    d = sub.data
    if "N" not in d or sub.signal not in KEYS:
        return None
    key = KEYS[sub.signal]
    r = sub.residual(dict(params, **{key: None}))
    phase = pulsation_phase(d["t"], d["N"])
    segment = steady_segments(d["N"])
    a, b = np.zeros(r.size), np.zeros(r.size)
    for seg in np.unique(segment):
        rows = segment == seg
        fit = rows & sub.train
        if fit.sum() < 10:
            continue
        design = np.column_stack([np.sin(phase[fit]), np.cos(phase[fit]), np.ones(fit.sum())])
        coef, *_ = np.linalg.lstsq(design, r[fit], rcond=None)
        a[rows], b[rows] = coef[0], coef[1]
    amplitude = float(np.median(np.hypot(a, b)[sub.train]))
    after = dict(params, **{key: (a, b)})
    N_med = float(np.median(d["N"]))
    true_hz = float(pulsation_frequency_Hz(N_med))
    parameters = {"apparent_hz": float(apparent_frequency_Hz(true_hz, d.fs_hz)), "true_hz": true_hz, "amplitude": amplitude,
                  "at_N_rpm": N_med}
    if sub.signal == "p_ic":
        wt = 2.0 * np.pi * true_hz * params["p_ic_lag_s"]
        after["p_ic_pulsation_kPa"] = parameters["before_sensor_lag"] = amplitude * float(np.sqrt(1.0 + wt * wt))
    longest = segment == np.bincount(segment).argmax()
    apparent = apparent_frequency_Hz(pulsation_frequency_Hz(np.median(d["N"][longest])), d.fs_hz)
    peak = spectral_peak_ratio(r[longest], d.fs_hz, float(apparent))
    return Finding("aliased_pulsation", sub.signal, parameters, after, {"spectral_peak_ratio": peak}, amplitude >= 0.3)
