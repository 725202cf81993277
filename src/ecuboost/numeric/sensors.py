"""Exhaust pulsation frequency, its sampled alias and the 2 Hz low-pass (thesis 2.2.1)."""

import numpy as np


CYLINDERS = 4
PULSATION_HZ_PER_RPM = CYLINDERS / 2.0 / 60.0
"""Exhaust-valve openings per second per rpm of the four-stroke engine: cylinders/2 per revolution, f = N/30."""


def pulsation_frequency_Hz(N_rpm):
    """Exhaust pulsation frequency (Hz) at N_rpm (rpm), thesis 2.2.1."""
    return PULSATION_HZ_PER_RPM * np.asarray(N_rpm, dtype=np.float64)


def apparent_frequency_Hz(f_Hz, fs_Hz):
    """Alias (Hz) of a tone f_Hz sampled at fs_Hz unfiltered."""
    folded = np.mod(np.asarray(f_Hz, dtype=np.float64), fs_Hz)
    return np.minimum(folded, fs_Hz - folded)


def lowpass(x, fs_Hz, cutoff_Hz=2.0, order=4):
    """Zero-phase Butterworth low-pass of x sampled at fs_Hz; default the thesis' 2 Hz."""
    from scipy import signal  # imported here: loading scipy.signal takes seconds, the plant itself never needs it

    sos = signal.butter(order, cutoff_Hz, btype="low", fs=fs_Hz, output="sos")
    return signal.sosfiltfilt(sos, np.asarray(x, dtype=np.float64))
