"""Time stamps of a log: checks, records split at pauses, linear interpolation onto another time base.

Jittered and irregular steps are kept as they are. A non-finite or backwards time stamp is an
error naming its row; rows that repeat a time stamp are merged into one (each column the mean of
its finite values there) with a warning naming the rows, so that every reader, ``import`` and
the analysis see the same strictly increasing t. A pause longer than PAUSE_S splits the log into
records.
"""

import numpy as np

from ecuboost.errors import DataFormatError

PAUSE_S = 1.0
"""A step between two time stamps longer than this (s) starts a new record."""
LISTED = 5
"""How many rows a warning names before it only counts the rest."""


def rows_text(indices, row):
    """Text naming the first LISTED of ``indices`` with ``row`` and counting the rest."""
    named = ", ".join(row(int(i)) for i in indices[:LISTED])
    return named + (f" and {len(indices) - LISTED} more" if len(indices) > LISTED else "")


def check(t, row, path):
    """Raise DataFormatError at the first non-finite or backwards time stamp of ``t`` (s)."""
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


def merge_repeated(columns, row, path, notes) -> tuple:
    """Return (columns, kept row indices) with rows repeating the time stamp before them merged into one.

    Each column of a merged row is the mean of its finite values on those rows (NaN if none);
    ``columns`` (name -> array, "t" among them, non-decreasing) is left as it is; a note names the rows."""
    t = columns["t"]
    same = np.flatnonzero(np.diff(t) == 0) + 1
    if not same.size:
        return columns, np.arange(t.size)
    starts = np.flatnonzero(np.concatenate(([True], np.diff(t) != 0)))
    merged = {}
    for name, values in columns.items():
        values = np.asarray(values, dtype=np.float64)
        finite = np.isfinite(values)
        total = np.add.reduceat(np.where(finite, values, 0.0), starts)
        count = np.add.reduceat(finite.astype(np.int64), starts)
        with np.errstate(invalid="ignore", divide="ignore"):
            merged[name] = np.where(count > 0, total / np.maximum(count, 1), np.nan)
    notes.append(f"{path}: {same.size} rows repeat the time stamp of the row before; merged into it (the mean of "
                 f"each column's values): {rows_text(same, row)}")
    return merged, starts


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
