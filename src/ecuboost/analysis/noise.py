"""White noise on sampled series (signal units): robust estimates from second differences."""

import numpy as np

from ecuboost.analysis.memo import Memo

NOISES = Memo(4)
"""The latest noise estimates per series."""


def series_noise(x):
    """White-noise std (signal units) of series x, robust, from second differences."""
    return NOISES.get(lambda: second_difference_noise(np.diff(x, 2)), (x,), ())


def second_difference_noise(d2):
    """White-noise std from second differences d2: 1.4826 MAD(d2) / sqrt(6)."""
    return 1.4826 * float(np.median(np.abs(d2 - np.median(d2)))) / np.sqrt(6.0) if d2.size else 0.0


def moving_samples(x):
    """Samples differing from both neighbours: a held value (limit, cap, quantisation) carries no noise."""
    still = np.r_[False, x[1:] == x[:-1]]
    return ~(still | np.r_[still[1:], False])


def moving_noise(x):
    """series_noise over the moving samples only (a duty held at its cap would hide the rest's noise)."""
    if x.size < 3:
        return 0.0
    return second_difference_noise(np.diff(x, 2)[moving_samples(x)[1:-1]])
