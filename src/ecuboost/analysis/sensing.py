"""Measured signals through their sensor terms: gain, bias, first-order lag, pulsation at N/30 Hz (thesis 2.2.1)."""

import numpy as np

from ecuboost.analysis import series
from ecuboost.analysis.memo import Memo
from ecuboost.numeric.sensors import pulsation_frequency_Hz

GAIN_REFERENCES = ("p_ic", "p_im")
"""Boost pressures whose gain error scales the rise above ambient pressure p_amb."""


def pulsation_phase(t_s, N_rpm):
    """Exhaust-valve phase (rad) of N/30 Hz (four cylinders, four-stroke; thesis 2.2.1), trapezoid-integrated."""
    f = pulsation_frequency_Hz(N_rpm)
    steps = 0.5 * (f[1:] + f[:-1]) * np.diff(t_s)
    return 2.0 * np.pi * np.concatenate(([0.0], np.cumsum(steps)))


def sensor_lag(t_s, x, tau_s):
    """1/(tau s + 1) (tau_s in s) of x, FOH-discretised, at rest on x[0]."""
    if tau_s <= 0.0:
        return x
    return series.first_order_lag(x, float(t_s[1] - t_s[0]), float(tau_s))


def centred_mean(x, window):
    """Centred moving mean of x over ``window`` samples (shifted inside at the ends)."""
    sums = np.concatenate(([0.0], np.cumsum(x)))
    lo = np.maximum(np.arange(x.size) - window // 2, 0)
    hi = np.minimum(lo + window, x.size)
    lo = np.maximum(hi - window, 0)
    return (sums[hi] - sums[lo]) / (hi - lo)


def steady_segments(N_rpm, tol_rpm=20.0):
    """Segment number per sample; speed jumps beyond tol_rpm (rpm) start one."""
    return np.concatenate(([0], np.cumsum(np.abs(np.diff(N_rpm)) > tol_rpm)))


def pulsation_term(cols, ab):
    """a*sin(phase) + b*cos(phase) (signal units), or None."""
    if ab is None:
        return 0.0
    a, b = ab
    sin, cos = crank_sin_cos(cols["t"], cols["N"])
    return a * sin + b * cos


_CRANK = []
"""(t, N, sin, cos) of the latest record: every pulsation on it shares them (its arrays are held, so ``is`` holds)."""


def crank_sin_cos(t_s, N_rpm):
    """sin and cos of the exhaust-valve phase at N_rpm (rpm) over t_s (s), kept for the latest arrays."""
    if not (_CRANK and _CRANK[0] is t_s and _CRANK[1] is N_rpm):
        phase = pulsation_phase(t_s, N_rpm)
        _CRANK[:] = (t_s, N_rpm, np.sin(phase), np.cos(phase))
    return _CRANK[2], _CRANK[3]


def gain_reference(signal, cols):
    """What ``signal``'s gain scales the rise above: p_amb (kPa) for boost, else 0."""
    return cols["p_amb"] if signal in GAIN_REFERENCES else 0.0


def measured(model, signal, cols, x):
    """What ``signal``'s sensor reads for true x: gain, bias, lag, pulsation."""
    sensor = model.sensor(signal)
    if sensor.gain != 1.0:
        ref = gain_reference(signal, cols)
        x = ref + sensor.gain * (x - ref)
    out = sensor_lag(cols["t"], x + sensor.bias if sensor.bias != 0.0 else x, sensor.lag_s)
    return out if sensor.pulsation is None else out + pulsation_term(cols, sensor.pulsation)


def unmeasured(model, signal, cols):
    """Measured ``signal`` less pulsation, bias and gain (lag not inverted)."""
    return unsensed(model.sensor(signal), signal, cols)


FEEDING_PRESSURES = Memo(4)
"""The latest feeding pressures with their sensor terms taken off."""


SUPPLIES = Memo(4)
"""The latest supply pressure series (the simulated p_ac scaled by model.supply_scale)."""


def feeding_pressure(model, signal, cols):
    """Logged p_ac or p_bc (kPa) less its sensor terms, lag too (x = y + tau dy/dt); p_ac scaled by supply_scale."""
    if signal == "p_ac" and model.supply_scale is not None:
        scale = float(model.supply_scale)
        return SUPPLIES.get(lambda: cols["p_amb"] + scale * (cols["p_ac"] - cols["p_amb"]), (cols["p_ac"], cols["p_amb"]),
                            scale)
    sensor = model.feeds.get(signal)
    if sensor is None:
        return cols[signal]

    def evaluate():
        """Logged series less the sensor terms."""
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
    """Measured ``signal`` less ``sensor``'s pulsation, bias and gain (lag not inverted)."""
    x = cols[signal]
    if sensor.pulsation is not None:
        x = x - pulsation_term(cols, sensor.pulsation)
    if sensor.bias != 0.0:
        x = x - sensor.bias
    if sensor.gain != 1.0:
        ref = gain_reference(signal, cols)
        x = ref + (x - ref) / sensor.gain
    return x
