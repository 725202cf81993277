"""Time stamps of a log: checks, records split at pauses, linear interpolation onto another time base.

Jittered and irregular steps are kept as they are. A non-finite or backwards time stamp is an
error naming its row; repeated stamps are kept, in order, with a warning naming the rows (the
analysis decides how to use them). A pause longer than PAUSE_S splits the log into records.
"""

import numpy as np

from ecuboost.errors import DataFormatError

PAUSE_S = 1.0
"""A step between two time stamps longer than this (s) starts a new record."""
LISTED = 5
"""How many rows a warning names before it only counts the rest."""


def _rows(indices, row):
    """Text naming the first LISTED of ``indices`` with ``row`` and counting the rest."""
    named = ", ".join(row(int(i)) for i in indices[:LISTED])
    return named + (f" and {len(indices) - LISTED} more" if len(indices) > LISTED else "")


def check(t, row, path, notes):
    """Raise DataFormatError at the first non-finite or backwards time stamp of ``t`` (s); note repeated stamps."""
    if t.size == 0:
        raise DataFormatError(f"{path}: no samples")
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        raise DataFormatError(f"{path}: {row(int(bad[0]))}: time stamp is {t[bad[0]]}, must be a finite number")
    steps = np.diff(t)
    back = np.flatnonzero(steps < 0)
    if back.size:
        i = int(back[0]) + 1
        raise DataFormatError(f"{path}: {row(i)}: time goes back from {t[i - 1]:.9g} s to {t[i]:.9g} s")
    same = np.flatnonzero(steps == 0) + 1
    if same.size:
        notes.append(f"{path}: {same.size} repeated time stamps, kept in order: {_rows(same, row)}")


def records(t):
    """Return the (start, stop) row ranges of ``t`` (s) between pauses longer than PAUSE_S."""
    cuts = (np.flatnonzero(np.diff(t) > PAUSE_S) + 1).tolist()
    return tuple(zip([0, *cuts], [*cuts, t.size]))


def onto(t, stamps, values):
    """Interpolate ``values`` sampled at ``stamps`` (s) linearly onto ``t`` (s); NaN outside the stamps' span."""
    if stamps.size == 0:
        return np.full(t.size, np.nan)
    out = np.interp(t, stamps, values)
    out[(t < stamps[0]) | (t > stamps[-1])] = np.nan
    return out
