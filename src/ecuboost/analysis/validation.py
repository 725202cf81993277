"""Which samples fit an effect and which judge it: the validation scheme fitted to the record.

Held-out records; else a 6 s time split for long records; else leave-one-step-out for a step test; else
blocked folds. Folds are judged by the model fitted on the others; the estimate uses the whole record.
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
"""Most steps of a record validated leave-one-step-out (at least MIN_STEPS; else blocked folds)."""
MIN_HOLD_SHARE = 0.8
"""Least share of a record in holds for leave-one-step-out: a step test, not ramps with an incidental step."""


@dataclass(frozen=True, eq=False)
class Scheme:
    """Validation scheme: name, detail, fitting mask, (train, held-out) masks of its folds."""

    name: str
    detail: str
    fit: np.ndarray
    folds: tuple
    refit: bool
    """True: each fold's model is re-estimated on its own training samples (cross-validation)."""

    @property
    def heldout(self) -> np.ndarray:
        """Samples some fold holds out."""
        return np.logical_or.reduce([h for _, h in self.folds])

    def describe(self) -> str:
        """One line: name (detail)."""
        return f"{self.name} ({self.detail})"


def time_split(t_s, valid) -> Scheme:
    """SPLIT_BLOCK_S blocks over t_s (s): two of three train, the third is held out."""
    block = np.floor((t_s - t_s[0]) / SPLIT_BLOCK_S).astype(np.int64)
    heldout = (block % 3) == 2
    train = valid & ~heldout
    return Scheme(TIME_SPLIT, f"{SPLIT_BLOCK_S:g} s blocks, two of every three train, the third is held out",
                  train, ((train, valid & heldout),), False)


def per_operating_point(scheme, data) -> Scheme:
    """``scheme`` for per-node estimates: blocked folds instead of the time split (its held-out speeds go unseen)."""
    return blocked_folds(data["t"], data.valid) if scheme.name == TIME_SPLIT else scheme


def blocked_folds(t_s, valid) -> Scheme:
    """Contiguous blocks over t_s (s) dealt round-robin into FOLDS folds."""
    duration = float(t_s[-1] - t_s[0])
    block_s = max(FOLD_BLOCK_S, duration / (3 * FOLDS))
    block = np.minimum(np.floor((t_s - t_s[0]) / block_s).astype(np.int64), int(duration // block_s) - 1)
    fold = block % FOLDS
    folds = tuple((valid & (fold != k), valid & (fold == k)) for k in range(FOLDS))
    return Scheme("blocked cross-validation", f"{FOLDS} folds of contiguous {block_s:.3g} s blocks", valid, folds, True)


def holds(t_s, u, width, min_hold_s=MIN_HOLD_S):
    """(start, stop) ranges where u stays within ``width`` for min_hold_s (s)."""
    out, start = [], 0
    for i in range(1, u.size + 1):
        if i == u.size or abs(u[i] - u[start]) > width:
            if t_s[i - 1] - t_s[start] >= min_hold_s:
                out.append((start, i))
            start = i
    return out


def steps(t_s, u, jump, width, min_hold_s=MIN_HOLD_S):
    """First sample after each hold where u steps by ``jump`` to the next hold."""
    found = holds(t_s, u, width, min_hold_s)
    return [b0 for (a0, b0), (a1, b1) in zip(found[:-1], found[1:])
            if a1 - b0 <= 1 and abs(float(np.median(u[a1:b1])) - float(np.median(u[a0:b0]))) >= jump]


def record_steps(data):
    """(input, step indices per record, hold share) of the first STEP_INPUTS column logged, or None."""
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
    """One fold per step (up to the next step) and one per record's start before its first step."""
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
    """Held-out records judge the model fitted on the training ones."""
    return Scheme("held-out records", "fitted on the training records, judged on the held-out ones", train,
                  ((train, heldout),), False)


def choose(data) -> Scheme:
    """The scheme for ``data`` (see the module docstring)."""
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
