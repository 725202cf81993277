"""Which samples fit an effect and which judge it: the validation scheme fitted to the record.

- ``held-out records``: records given with ``--heldout`` judge; the training records fit.
- ``time split``: records of at least TIME_SPLIT_MIN_S: 6 s blocks, two of every three fit, the third judges
  (not for estimates per operating point, see ``per_operating_point``).
- ``leave-one-step-out``: shorter records (down to MIN_DURATION_S) whose input steps (p_ref when
  logged, else the duty) MIN_STEPS to MAX_STEPS times from one hold to another, the holds covering
  MIN_HOLD_SHARE of the record (a step test): one fold per step,
  holding out the response from that step to the next step (or the record's end), and one fold of
  what precedes the first step.
- ``blocked cross-validation``: other short records: contiguous blocks of at least 1 s dealt
  round-robin into FOLDS folds.
In both cross-validations each fold is judged by the model fitted on the others, the held-out figures
pool the folds, and the reported estimate is fitted on the whole record.
"""

from dataclasses import dataclass

import numpy as np

from ecuboost.errors import DataFormatError

SPLIT_BLOCK_S = 6.0
"""Length (s) of the alternating blocks of the time split: two blocks train, the third is held out."""
TIME_SPLIT = "time split"
TIME_SPLIT_MIN_S = 3 * SPLIT_BLOCK_S
"""Shortest record (s) judged by the time split."""
MIN_DURATION_S = 5.0
"""Shortest record (s) the analysis accepts."""
FOLDS = 5
"""Folds of the blocked cross-validation."""
FOLD_BLOCK_S = 1.0
"""Shortest contiguous block (s) of the blocked cross-validation."""
STEP_INPUTS = (("p_ref", 5.0, 1.0), ("wg_dc", 5.0, 0.5))
"""(input, smallest step, widest hold) in its unit (kPa, % duty): the first one logged is the one whose steps count."""
MIN_HOLD_S = 0.4
"""Shortest hold (s): a step goes from one hold to the next, with at most one sample between."""
MIN_STEPS = 3
MAX_STEPS = 12
"""Records with this many steps are validated leave-one-step-out (outside: blocked cross-validation) ..."""
MIN_HOLD_SHARE = 0.8
"""... when holds cover at least this share of them (a step test, not ramps with an incidental step)."""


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
    return Scheme(TIME_SPLIT, f"{SPLIT_BLOCK_S:g} s blocks, two of every three train, the third is held out",
                  train, ((train, valid & heldout),), False)


def per_operating_point(scheme, data) -> Scheme:
    """``scheme`` for estimates made per operating point (a feedforward node): blocked cross-validation in place of the
    time split, whose held-out block holds the speeds a pull passes then and its training blocks never saw; other
    schemes as they are."""
    return blocked_folds(data["t"], data.valid) if scheme.name == TIME_SPLIT else scheme


def blocked_folds(t_s, valid) -> Scheme:
    """Blocked cross-validation over t_s (s): contiguous blocks dealt round-robin into FOLDS folds."""
    duration = float(t_s[-1] - t_s[0])
    block_s = max(FOLD_BLOCK_S, duration / (3 * FOLDS))
    block = np.minimum(np.floor((t_s - t_s[0]) / block_s).astype(np.int64), int(duration // block_s) - 1)
    fold = block % FOLDS
    folds = tuple((valid & (fold != k), valid & (fold == k)) for k in range(FOLDS))
    return Scheme("blocked cross-validation", f"{FOLDS} folds of contiguous {block_s:.3g} s blocks", valid, folds, True)


def holds(t_s, u, width, min_hold_s=MIN_HOLD_S):
    """(start, stop) sample ranges where u stays within ``width`` of its first value for at least min_hold_s (s)."""
    out, start = [], 0
    for i in range(1, u.size + 1):
        if i == u.size or abs(u[i] - u[start]) > width:
            if t_s[i - 1] - t_s[start] >= min_hold_s:
                out.append((start, i))
            start = i
    return out


def steps(t_s, u, jump, width, min_hold_s=MIN_HOLD_S):
    """Sample indices where u steps by at least ``jump`` from one hold (``width``) to the next: the first sample
    after the earlier hold (at most one sample lies between the holds)."""
    found = holds(t_s, u, width, min_hold_s)
    return [b0 for (a0, b0), (a1, b1) in zip(found[:-1], found[1:])
            if a1 - b0 <= 1 and abs(float(np.median(u[a1:b1])) - float(np.median(u[a0:b0]))) >= jump]


def record_steps(data):
    """(input name, step sample indices within each record, share of samples in holds) of the first STEP_INPUTS
    column ``data`` has, or None."""
    for name, jump, width in STEP_INPUTS:
        if name in data:
            t, u = data["t"], data[name]
            at, held = [], 0
            for part in data.records():
                rows = slice(part.start, part.stop)
                at += [part.start + i for i in steps(t[rows], u[rows], jump, width)]
                held += sum(b - a for a, b in holds(t[rows], u[rows], width))
            return name, at, held / len(data)
    return None


def leave_one_step_out(data, name, at, valid) -> Scheme:
    """One fold per step at the sample indices ``at`` (the samples up to the next step or record end), and one per
    record's stretch before its first step."""
    t = data["t"]
    bounds = sorted(set(at) | {p.start for p in data.records()} | {p.stop for p in data.records()})
    folds = []
    for start, stop in zip(bounds[:-1], bounds[1:]):
        heldout = np.zeros(t.size, dtype=bool)
        heldout[start:stop] = True
        folds.append((valid & ~heldout, valid & heldout))
    when = ", ".join(f"{t[i] - t[0]:.3g}" for i in at)
    return Scheme("leave-one-step-out", f"{len(folds)} folds, each holding out the response to one {name} step "
                  f"until the next, or what precedes the first; steps at {when} s", valid, tuple(folds), True)


def heldout_records(train, heldout) -> Scheme:
    """Records given as held-out judge the model fitted on the training records."""
    return Scheme("held-out records", "fitted on the training records, judged on the held-out ones", train,
                  ((train, heldout),), False)


def choose(data) -> Scheme:
    """The scheme fitted to ``data``: held-out records if any, else the time split if long enough, else
    leave-one-step-out if the input steps, else blocked folds."""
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
    found = record_steps(data)
    if found is not None and MIN_STEPS <= len(found[1]) <= MAX_STEPS and found[2] >= MIN_HOLD_SHARE:
        return leave_one_step_out(data, found[0], found[1], valid)
    return blocked_folds(t, valid)
