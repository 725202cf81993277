"""The aliased_pulsation effect: exhaust-valve pulsation at N/30 Hz seen at its alias (section 2.2.1)."""

import numpy as np
from ecuboost.analysis.effects import Effect, Finding, register
from ecuboost.analysis.residuals import welch
from ecuboost.analysis.sensing import pulsation_phase, steady_segments
from ecuboost.numeric.sensors import apparent_frequency_Hz, pulsation_frequency_Hz


MIN_SPECTRUM_SAMPLES = 8
"""Fewest samples of one constant speed a spectrum is taken over (a ramp at a low rate changes speed every sample)."""


def spectral_peak_ratio(residual, fs_hz, apparent_hz):
    """Welch power at apparent_hz over the spectrum's median (1: no peak); None under MIN_SPECTRUM_SAMPLES."""
    nper = int(min(residual.size, 4 * fs_hz))
    if nper < MIN_SPECTRUM_SAMPLES:
        return None
    f, p = welch(residual - residual.mean(), fs_hz, nper)
    i = int(np.argmin(np.abs(f - apparent_hz)))
    return float(p[max(i - 1, 0): i + 2].max() / np.median(p))


@register
class AliasedPulsation(Effect):
    """Pulsation of ``amplitude`` (signal units) at N/30 Hz, seen at its alias."""

    name = "aliased_pulsation"
    on_fallback = True
    signals = ("p_wg", "wg_pos", "p_ic", "p_im", "p_ac", "p_bc")

    def applies(self, sub):
        """Tried on the submodel's own output."""
        return sub.signal in self.signals

    def knob(self, signal):
        """sensor.pulsation_kPa carries the p_ic pulsation before the sensor lag."""
        return ("sensor.pulsation_kPa", "amplitude_before_lag") if signal == "p_ic" else None

    def estimate(self, sub, model):
        """Residual regressed on sin/cos of the crank phase per constant-speed segment."""
        d = sub.data
        if "N" not in d:
            return None
        r = sub.residual(model.with_sensor(sub.signal, pulsation=None))
        phase = pulsation_phase(d["t"], d["N"])
        segment = steady_segments(d["N"])
        a, b = np.zeros(r.size), np.zeros(r.size)
        edges = np.r_[0, np.flatnonzero(np.diff(segment)) + 1, r.size]  # segments are contiguous runs
        for start, stop in zip(edges[:-1], edges[1:]):
            fit = sub.train[start:stop]
            if fit.sum() < 10:
                continue
            p, y = phase[start:stop][fit], r[start:stop][fit]
            design = np.column_stack([np.sin(p), np.cos(p), np.ones(p.size)])
            coef, *_ = np.linalg.lstsq(design, y, rcond=None)
            a[start:stop], b[start:stop] = coef[0], coef[1]
        amplitude = float(np.median(np.hypot(a, b)[sub.train]))
        N_med = float(np.median(d["N"]))
        true_hz = float(pulsation_frequency_Hz(N_med))
        wt = 2.0 * np.pi * true_hz * model.sensor(sub.signal).lag_s
        before_lag = amplitude * float(np.sqrt(1.0 + wt * wt))
        after = model.with_sensor(sub.signal, pulsation=(a, b), pulsation_amplitude=before_lag)
        parameters = {"apparent_hz": float(apparent_frequency_Hz(true_hz, d.fs_hz)), "true_hz": true_hz, "amplitude": amplitude,
                      "amplitude_before_lag": before_lag, "at_N_rpm": N_med}
        longest = segment == np.bincount(segment).argmax()
        apparent = apparent_frequency_Hz(pulsation_frequency_Hz(np.median(d["N"][longest])), d.fs_hz)
        peak = spectral_peak_ratio(r[longest], d.fs_hz, float(apparent))
        return Finding(self.name, sub.signal, parameters, after, {"spectral_peak_ratio": peak}, amplitude >= 0.3)

    def change(self, model, parameters, cols):
        """Model with amplitude * sin(phase + crank phase) on parameters['sensor'] (default p_wg)."""
        amplitude, phase = parameters["amplitude"], parameters["phase"]
        ones = np.ones(len(cols["t"]))
        return model.with_sensor(parameters.get("sensor", "p_wg"), pulsation_amplitude=amplitude,
                                 pulsation=(amplitude * np.cos(phase) * ones, amplitude * np.sin(phase) * ones))
