"""Which samples fit an effect and which judge it: the validation scheme fitted to the record.

- ``held-out records``: records given with ``--heldout`` judge; the training records fit.
- ``time split``: records of at least TIME_SPLIT_MIN_S: 6 s blocks, two of every three fit, the third judges.
- ``blocked cross-validation``: shorter records (down to MIN_DURATION_S): contiguous blocks of at least
  1 s dealt round-robin into FOLDS folds; each fold is judged by the model fitted on the others, the
  held-out figures pool the folds, and the reported estimate is fitted on the whole record.
"""

from dataclasses import dataclass

import numpy as np

from ecuboost.errors import DataFormatError

SPLIT_BLOCK_S = 6.0
"""Length (s) of the alternating blocks of the time split: two blocks train, the third is held out."""
TIME_SPLIT_MIN_S = 3 * SPLIT_BLOCK_S
"""Shortest record (s) judged by the time split."""
MIN_DURATION_S = 5.0
"""Shortest record (s) the analysis accepts."""
FOLDS = 5
"""Folds of the blocked cross-validation."""
FOLD_BLOCK_S = 1.0
"""Shortest contiguous block (s) of the blocked cross-validation."""


@dataclass(frozen=True, eq=False)
class Scheme:
    """Validation scheme: its name and detail, the fitting mask, and the (train, held-out) masks of its folds."""

    name: str
    detail: str
    fit: np.ndarray
    folds: tuple
    refit: bool
    """True: each fold's model is re-estimated on its own training samples (cross-validation)."""

    @property
    def heldout(self) -> np.ndarray:
        """Every sample some fold holds out."""
        return np.logical_or.reduce([h for _, h in self.folds])

    def describe(self) -> str:
        """One line: name (detail)."""
        return f"{self.name} ({self.detail})"


def time_split(t_s, valid) -> Scheme:
    """Time split over t_s (s): SPLIT_BLOCK_S blocks, two of every three train, the third is held out."""
    block = np.floor((t_s - t_s[0]) / SPLIT_BLOCK_S).astype(np.int64)
    heldout = (block % 3) == 2
    train = valid & ~heldout
    return Scheme("time split", f"{SPLIT_BLOCK_S:g} s blocks, two of every three train, the third is held out",
                  train, ((train, valid & heldout),), False)


def blocked_folds(t_s, valid) -> Scheme:
    """Blocked cross-validation over t_s (s): contiguous blocks dealt round-robin into FOLDS folds."""
    duration = float(t_s[-1] - t_s[0])
    block_s = max(FOLD_BLOCK_S, duration / (3 * FOLDS))
    block = np.minimum(np.floor((t_s - t_s[0]) / block_s).astype(np.int64), int(duration // block_s) - 1)
    fold = block % FOLDS
    folds = tuple((valid & (fold != k), valid & (fold == k)) for k in range(FOLDS))
    return Scheme("blocked cross-validation", f"{FOLDS} folds of contiguous {block_s:.3g} s blocks", valid, folds, True)


def heldout_records(train, heldout) -> Scheme:
    """Records given as held-out judge the model fitted on the training records."""
    return Scheme("held-out records", "fitted on the training records, judged on the held-out ones", train,
                  ((train, heldout),), False)


def choose(data) -> Scheme:
    """The scheme fitted to ``data``: held-out records if any, else the time split if long enough, else folds."""
    t, valid = data["t"], data.valid
    heldout = data.heldout_mask()
    duration = float(np.sum(~heldout)) / data.fs_hz
    if duration < MIN_DURATION_S:
        raise DataFormatError(f"{data.source}: {duration:.3g} s of data; the analysis needs at least "
                              f"{MIN_DURATION_S:g} s")
    if heldout.any():
        return heldout_records(valid & ~heldout, valid & heldout)
    if duration >= TIME_SPLIT_MIN_S:
        return time_split(t, valid)
    return blocked_folds(t, valid)
