"""Measured signals through their sensor terms: gain about a reference, bias, first-order lag, exhaust pulsation
at N/30 Hz (thesis 2.2.1), and the feeding pressures of the solenoid with the terms their own path found taken off."""

import numpy as np

from ecuboost.analysis import series
from ecuboost.analysis.memo import Memo
from ecuboost.numeric.sensors import pulsation_frequency_Hz

GAIN_REFERENCES = ("p_ic", "p_im")
"""Boost pressures whose gain error scales the rise above ambient pressure p_amb."""


def pulsation_phase(t_s, N_rpm):
    """Exhaust-valve phase (rad) integrated (trapezoids) from N/30 Hz (4 cylinders, four-stroke, section 2.2.1)."""
    f = pulsation_frequency_Hz(N_rpm)
    steps = 0.5 * (f[1:] + f[:-1]) * np.diff(t_s)
    return 2.0 * np.pi * np.concatenate(([0.0], np.cumsum(steps)))


def sensor_lag(t_s, x, tau_s):
    """First-order lag 1/(tau s + 1) (tau_s in s) of the sampled signal x, FOH-discretised, at rest on x[0]."""
    if tau_s <= 0.0:
        return x
    return series.first_order_lag(x, float(t_s[1] - t_s[0]), float(tau_s))


def centred_mean(x, window):
    """Mean of x over ``window`` samples centred on each sample (near the ends the whole window, shifted inside), from
    cumulative sums."""
    sums = np.concatenate(([0.0], np.cumsum(x)))
    lo = np.maximum(np.arange(x.size) - window // 2, 0)
    hi = np.minimum(lo + window, x.size)
    lo = np.maximum(hi - window, 0)
    return (sums[hi] - sums[lo]) / (hi - lo)


def steady_segments(N_rpm, tol_rpm=20.0):
    """Segment number of every sample: a new segment starts where speed jumps by more than tol_rpm (rpm)."""
    return np.concatenate(([0], np.cumsum(np.abs(np.diff(N_rpm)) > tol_rpm)))


def pulsation_term(cols, ab):
    """Pulsation a*sin(phase) + b*cos(phase) (signal units), a and b per sample (or None: no pulsation)."""
    if ab is None:
        return 0.0
    a, b = ab
    sin, cos = crank_sin_cos(cols["t"], cols["N"])
    return a * sin + b * cos


_CRANK = []
"""(t, N, sin, cos) of the latest record: every pulsation on it shares them (its arrays are held, so ``is`` holds)."""


def crank_sin_cos(t_s, N_rpm):
    """sin and cos of the exhaust-valve phase over t_s (s) at N_rpm (rpm), kept for the latest pair of arrays."""
    if not (_CRANK and _CRANK[0] is t_s and _CRANK[1] is N_rpm):
        phase = pulsation_phase(t_s, N_rpm)
        _CRANK[:] = (t_s, N_rpm, np.sin(phase), np.cos(phase))
    return _CRANK[2], _CRANK[3]


def gain_reference(signal, cols):
    """What the gain of ``signal`` scales the rise above: ambient pressure p_amb (kPa) for a boost pressure, else 0."""
    return cols["p_amb"] if signal in GAIN_REFERENCES else 0.0


def measured(model, signal, cols, x):
    """What the sensor of ``signal`` reads for the true series x: gain about its reference, bias, first-order lag,
    then pulsation."""
    sensor = model.sensor(signal)
    if sensor.gain != 1.0:
        ref = gain_reference(signal, cols)
        x = ref + sensor.gain * (x - ref)
    out = sensor_lag(cols["t"], x + sensor.bias if sensor.bias != 0.0 else x, sensor.lag_s)
    return out if sensor.pulsation is None else out + pulsation_term(cols, sensor.pulsation)


def unmeasured(model, signal, cols):
    """The measured ``signal`` with its sensor's pulsation, bias and gain taken off (the lag is not inverted)."""
    return unsensed(model.sensor(signal), signal, cols)


FEEDING_PRESSURES = Memo(4)
"""The latest feeding pressures with their sensor terms taken off."""


SUPPLIES = Memo(4)
"""The latest supply pressure series (the simulated p_ac scaled by model.supply_scale)."""


def feeding_pressure(model, signal, cols):
    """The logged feeding pressure ``signal`` (p_ac or p_bc, kPa) with the sensor terms its own path found taken off,
    the lag too (x = y + lag * dy/dt, the slope of a cubic fitted over one lag); p_ac with its rise above p_amb
    scaled where the model has a supply_scale."""
    if signal == "p_ac" and model.supply_scale is not None:
        scale = float(model.supply_scale)
        return SUPPLIES.get(lambda: cols["p_amb"] + scale * (cols["p_ac"] - cols["p_amb"]), (cols["p_ac"], cols["p_amb"]),
                            scale)
    sensor = model.feeds.get(signal)
    if sensor is None:
        return cols[signal]

    def evaluate():
        """The logged series less the sensor's terms."""
        x = unsensed(sensor, signal, cols)
        if sensor.lag_s > 0.0 and x.size >= 5:
            from scipy.signal import savgol_filter  # imported here: scipy.signal takes long to load

            dt_s = float(cols["t"][1] - cols["t"][0])
            window = min(2 * max(2, int(round(sensor.lag_s / dt_s / 2.0))) + 1, x.size - (x.size % 2 == 0))
            x = x + sensor.lag_s * savgol_filter(x, window, 3, deriv=1, delta=dt_s, mode="interp")
        return x

    crank = () if sensor.pulsation is None else (cols["N"],)
    return FEEDING_PRESSURES.get(evaluate, (cols[signal], cols["t"], sensor) + crank, signal)


def unsensed(sensor, signal, cols):
    """The measured ``signal`` with the pulsation, bias and gain of ``sensor`` taken off (the lag is not inverted)."""
    x = cols[signal]
    if sensor.pulsation is not None:
        x = x - pulsation_term(cols, sensor.pulsation)
    if sensor.bias != 0.0:
        x = x - sensor.bias
    if sensor.gain != 1.0:
        ref = gain_reference(signal, cols)
        x = ref + (x - ref) / sensor.gain
    return x
