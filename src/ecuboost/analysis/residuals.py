"""Residual statistics of one submodel: whiteness (Ljung-Box), spectrum, cross-correlation, direction."""

import numpy as np
from scipy.fft import irfft, next_fast_len, rfft, rfftfreq
from scipy.special import chdtrc

from ecuboost.analysis.memo import Memo

LJUNG_BOX_LAGS = 20
WHITE_P = 0.01
"""Ljung-Box p-value below which residuals may be non-white (with MIN_SHARE of their variance predictable)."""
MIN_SHARE = 0.1
"""Least variance share predictable from the residuals' own past (AR fit) for them to be non-white."""
DECIMATE_HZ = 20.0
"""Residuals are averaged down to about this rate before the whiteness test (sensor noise is white)."""
SPEED_BINS_RPM = (0.0, 2500.0, 3000.0, 3500.0, 4000.0, 4500.0, 1e9)


def ljung_box(x, lags=LJUNG_BOX_LAGS):
    """Ljung-Box Q and p-value of x up to ``lags``."""
    x = x - x.mean()
    n = x.size
    denom = np.dot(x, x)
    if n <= lags + 1 or denom == 0:
        return 0.0, 1.0
    rho = np.array([np.dot(x[:-k], x[k:]) / denom for k in range(1, lags + 1)])
    q = n * (n + 2) * np.sum(rho * rho / (n - np.arange(1, lags + 1)))
    return float(q), float(chdtrc(lags, q))  # the chi-squared survival function


def decimated(x, fs_hz):
    """x averaged down to about DECIMATE_HZ (Hz)."""
    m = max(1, int(round(fs_hz / DECIMATE_HZ)))
    n = x.size // m * m
    return x[:n].reshape(-1, m).mean(axis=1)


def predictable_share(x, order=10):
    """Variance share of x explained by an AR(order) fit on its past (0 = white)."""
    x = x - x.mean()
    if x.size <= 3 * order:
        return 0.0
    past = np.column_stack([x[order - k - 1: x.size - k - 1] for k in range(order)])
    coef, *_ = np.linalg.lstsq(past, x[order:], rcond=None)
    innovation = x[order:] - past @ coef
    return float(max(0.0, 1.0 - np.var(innovation) / np.var(x[order:])))


def whiteness(r, fs_hz):
    """{'Q', 'p_value', 'share', 'white'} of residual r."""
    x = decimated(r, fs_hz)
    q, p = ljung_box(x)
    share = predictable_share(x)
    return {"Q": q, "p_value": p, "predictable_share": share, "white": p >= WHITE_P or share < MIN_SHARE}


def welch(x, fs_hz, nperseg):
    """Welch PSD of x (units^2/Hz, one-sided; periodic Hann, half overlap, detrended by mean): (Hz, densities)."""
    step = nperseg - nperseg // 2
    segments = np.lib.stride_tricks.sliding_window_view(x, nperseg)[::step]
    window = 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(nperseg) / nperseg)
    spectra = rfft((segments - segments.mean(axis=1, keepdims=True)) * window, axis=1)
    power = np.mean(spectra.real ** 2 + spectra.imag ** 2, axis=0) / (fs_hz * np.dot(window, window))
    power[1: (nperseg + 1) // 2] *= 2.0  # the negative frequencies folded in (not DC, not an even Nyquist)
    return rfftfreq(nperseg, 1.0 / fs_hz), power


def dominant_frequency(r, fs_hz):
    """Frequency (Hz) of the largest non-DC Welch power of r."""
    f, p = welch(r - r.mean(), fs_hz, int(min(r.size, 8 * fs_hz)))
    return float(f[1:][np.argmax(p[1:])])


def cross_correlation(r, x, fs_hz, max_lag_s=1.0):
    """Largest |normalised cross-correlation| of r with x up to max_lag_s, and its lag (s)."""
    return cross_correlations(r, {"x": x}, fs_hz, max_lag_s)["x"]


def cross_correlations(r, inputs, fs_hz, max_lag_s=1.0):
    """{name: (corr, lag s)} of r with every input; positive lag: r follows. Padded so circular equals linear."""
    r = r - r.mean()
    lags = int(max_lag_s * fs_hz)
    n = next_fast_len(r.size + lags + 1, real=True)
    spectrum = rfft(r, n)
    out = {}
    for name, x in inputs.items():
        x_spectrum, xx = SPECTRA.get(lambda x=x: centred_spectrum(x, n), (x,), n)
        scale = np.sqrt(np.dot(r, r) * xx)
        if scale == 0:
            out[name] = (0.0, 0.0)
            continue
        full = irfft(spectrum * np.conj(x_spectrum), n)
        window = np.concatenate((full[n - lags:], full[: lags + 1])) / scale
        i = int(np.argmax(np.abs(window)))
        out[name] = (float(window[i]), (i - lags) / fs_hz)
    return out


def centred_spectrum(x, n):
    """(rfft of x less its mean padded to n, its sum of squares)."""
    x = x - x.mean()
    return rfft(x, n), float(np.dot(x, x))


SPECTRA = Memo(16)
BINS = Memo(16)
"""Spectra and quantile bins of the latest inputs: the summaries before and after the extension share them."""


def quantile_bins(x, bins):
    """(edges, bin per sample) of ``bins`` quantile bins of x."""
    edges = np.unique(np.quantile(x, np.linspace(0.0, 1.0, bins + 1))) if x.size else x
    if edges.size < 2:
        return edges, None
    return edges, np.clip(np.searchsorted(edges, x, side="right") - 1, 0, edges.size - 2)


def binned(r, column, mask, bins=10):
    """{'x': centres, 'mean': means} of r in quantile bins of ``column`` over ``mask``."""
    edges, which = BINS.get(lambda: quantile_bins(column[mask], bins), (column, mask), bins)
    if which is None:
        return {"x": [], "mean": []}
    counts = np.bincount(which, minlength=edges.size - 1)
    sums = np.bincount(which, weights=r, minlength=edges.size - 1)
    keep = counts > 0
    centres = 0.5 * (edges[:-1] + edges[1:])
    return {"x": centres[keep].tolist(), "mean": (sums[keep] / counts[keep]).tolist()}


def summary(sub, model):
    """Residual statistics of ``sub`` under ``model``."""
    d = sub.data
    r_full = sub.residual(model)
    mask = sub.usable
    r = r_full[mask]
    out = {"signal": sub.signal, "samples": int(r.size), "mean": float(r.mean()) if r.size else None,
           "rms": float(np.sqrt(np.mean(r * r))) if r.size else None,
           "whiteness": whiteness(r_full, d.fs_hz), "dominant_hz": dominant_frequency(r_full, d.fs_hz)}
    if "N" in d:
        regions = {}
        for lo, hi in zip(SPEED_BINS_RPM[:-1], SPEED_BINS_RPM[1:]):
            sel = mask & (d["N"] >= lo) & (d["N"] < hi)
            if sel.sum() > 10:
                label = f"N {lo:.0f}-{hi:.0f} rpm" if hi < SPEED_BINS_RPM[-1] else f"N >= {lo:.0f} rpm"
                regions[label] = {"n": int(sel.sum()), "mean": float(r_full[sel].mean()),
                                  "rms": float(np.sqrt(np.mean(r_full[sel] ** 2)))}
        out["speed_regions"] = regions
    if "wg_dc" in d:
        u = d["wg_dc"]
        duty = {}
        for label, sel in (("below u_min", u <= model.u_min), ("active", (u > model.u_min) & (u < model.u_max)),
                           ("above u_max", u >= model.u_max)):
            sel = sel & mask
            if sel.sum() > 10:
                duty[label] = {"n": int(sel.sum()), "mean": float(r_full[sel].mean()),
                               "rms": float(np.sqrt(np.mean(r_full[sel] ** 2)))}
        out["duty_regions"] = duty
        du = np.gradient(u)
        up, down = mask & (du > 0), mask & (du < 0)
        if up.sum() > 10 and down.sum() > 10:
            out["rising_minus_falling"] = float(r_full[up].mean() - r_full[down].mean())
    out["against_input"] = {name: binned(r, d[name], mask) for name in sub.inputs}
    names = sub.inputs + tuple(n for n in ("t", "T_amb", "p_amb", "throttle") if n in d and n not in sub.inputs)
    xc = cross_correlations(r_full, {name: d[name] for name in names if np.ptp(d[name]) > 0}, d.fs_hz)
    out["cross_correlation"] = {name: {"corr": c, "lag_s": lag} for name, (c, lag) in xc.items()}
    return out
