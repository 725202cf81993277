"""White noise on sampled series (signal units): robust estimates from second differences."""

import numpy as np

from ecuboost.analysis.memo import Memo

NOISES = Memo(4)
"""The latest noise estimates per series."""


def series_noise(x):
    """Standard deviation (signal units) of the white noise on the sampled series x: robust, from its second
    differences."""
    return NOISES.get(lambda: second_difference_noise(np.diff(x, 2)), (x,), ())


def second_difference_noise(d2):
    """Standard deviation of the white noise whose second differences are d2: their robust spread (1.4826 times the
    median absolute deviation) over sqrt(6), the spread of x[i-1] - 2 x[i] + x[i+1] for unit white noise."""
    return 1.4826 * float(np.median(np.abs(d2 - np.median(d2)))) / np.sqrt(6.0) if d2.size else 0.0


def moving_samples(x):
    """Samples of x that differ from both neighbours (the ends from their one): a held value (a limit, a duty cap,
    a quantisation step) carries no noise."""
    still = np.r_[False, x[1:] == x[:-1]]
    return ~(still | np.r_[still[1:], False])


def moving_noise(x):
    """Standard deviation (signal units) of the white noise on x from the second differences about its moving
    samples only (a duty held at its cap through a spool would otherwise hide the noise of the rest)."""
    if x.size < 3:
        return 0.0
    return second_difference_noise(np.diff(x, 2)[moving_samples(x)[1:-1]])
