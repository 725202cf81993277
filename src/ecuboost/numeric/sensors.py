"""Sensor realism for analysis: exhaust-pulsation frequency, its alias when sampled, the 2 Hz low-pass (thesis 2.2.1).

The plant adds the pulsation to p_ic itself (``sensor.pulsation_kPa``) and the simulation samples it
without an anti-alias filter; the functions here say where it lands and remove it for static analysis.
"""

import numpy as np


CYLINDERS = 4
PULSATION_HZ_PER_RPM = CYLINDERS / 2.0 / 60.0
"""Exhaust-valve openings per second per rpm of the four-stroke engine: cylinders/2 per revolution, f = N/30."""


def pulsation_frequency_Hz(N_rpm):
    """Exhaust-valve pulsation frequency (Hz) at engine speed N_rpm (rpm, scalar or array), thesis 2.2.1."""
    return PULSATION_HZ_PER_RPM * np.asarray(N_rpm, dtype=np.float64)


def apparent_frequency_Hz(f_Hz, fs_Hz):
    """Frequency (Hz) at which a tone of f_Hz appears when sampled at fs_Hz without anti-alias filter."""
    folded = np.mod(np.asarray(f_Hz, dtype=np.float64), fs_Hz)
    return np.minimum(folded, fs_Hz - folded)


def lowpass(x, fs_Hz, cutoff_Hz=2.0, order=4):
    """Zero-phase Butterworth low-pass (scipy) of samples x taken at fs_Hz; by default the thesis' 2 Hz filter."""
    from scipy import signal  # imported here: loading scipy.signal takes seconds, the plant itself never needs it

    sos = signal.butter(order, cutoff_Hz, btype="low", fs=fs_Hz, output="sos")
    return signal.sosfiltfilt(sos, np.asarray(x, dtype=np.float64))
