"""Log time stamps: checks, merging of repeats, records split at pauses, interpolation.

A non-finite or backwards stamp is an error; repeats are merged so every reader gives strictly
increasing t; a pause over PAUSE_S starts a record.
"""

import numpy as np

from ecuboost.errors import DataFormatError

PAUSE_S = 1.0
"""A step between two time stamps longer than this (s) starts a new record."""
LISTED = 5
"""How many rows a warning names before it only counts the rest."""


def rows_text(indices, row):
    """Text naming the first LISTED of ``indices`` and counting the rest."""
    named = ", ".join(row(int(i)) for i in indices[:LISTED])
    return named + (f" and {len(indices) - LISTED} more" if len(indices) > LISTED else "")


def check(t, row, path):
    """DataFormatError at the first non-finite or backwards stamp of ``t`` (s)."""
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
    """(columns, kept rows) with rows repeating the stamp before merged (noted).

    A merged cell is the mean of the finite values (NaN if none); ``columns`` is not modified.
    """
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
    """(start, stop) rows of ``t`` (s) between pauses over PAUSE_S."""
    cuts = (np.flatnonzero(np.diff(t) > PAUSE_S) + 1).tolist()
    return tuple(zip([0, *cuts], [*cuts, t.size]))


def onto(t, stamps, values):
    """``values`` at ``stamps`` (s) interpolated onto ``t`` (s); NaN outside."""
    if stamps.size == 0:
        return np.full(t.size, np.nan)
    out = np.interp(t, stamps, values)
    out[(t < stamps[0]) | (t > stamps[-1])] = np.nan
    return out
