"""The learned feedforward correction's checks, TOML file (the ECU's non-volatile memory), folding.

Format in docs/controller.md; a file not matching its calibration is a CalibrationError naming the key.
"""

from pathlib import Path

import numpy as np

from ecuboost.calibration.rules import Axis, Grid, Number, Reader
from ecuboost.controller.layout import S_LEARNED
from ecuboost.errors import CalibrationError
from ecuboost.tomlfile import read_toml, write_toml

FORMAT = "ecuboost learned feedforward correction"
VERSION = 1
KEYS = ("format", "version", "p_ref", "N", "correction")
COMMENTS = {"p_ref": "boost reference axis [kPa] (the calibration's feedforward.p_ref)",
            "N": "engine speed axis [rpm] (the calibration's feedforward.N)",
            "correction": "learned duty correction [%]: one row per N, one column per p_ref"}


def learned_view(cal, state) -> np.ndarray:
    """Learned table (%) of ``state`` as an (n_N, n_p) view."""
    return state[S_LEARNED:].reshape(len(cal.ff_N), len(cal.ff_p_ref))


def start_table(path, cal) -> np.ndarray:
    """Learned table (%) saved in ``path``, zeros if none yet."""
    return read_learned(path, cal) if Path(path).exists() else zero_table(cal)


def zero_table(cal) -> np.ndarray:
    """Zero learned table (%), one row per N, one column per p_ref."""
    return np.zeros((len(cal.ff_N), len(cal.ff_p_ref)))


def check_learned(cal, table, source="learned table") -> np.ndarray:
    """``table`` as float64 (n_N, n_p); CalibrationError unless it fits ``cal`` (±limit_pct)."""
    array = np.asarray(table, dtype=np.float64)
    shape = (len(cal.ff_N), len(cal.ff_p_ref))
    if array.shape != shape:
        raise CalibrationError(f"{source}: must be {shape[0]} x {shape[1]} (feedforward N x p_ref), got {array.shape}")
    bad = np.argwhere(~(np.abs(array) <= cal.adapt_limit_pct))
    if bad.size:
        i, j = bad[0]
        raise CalibrationError(f"{source}: correction[{i}][{j}] = {float(array[i, j])!r} outside "
                               f"±feedforward_adaptation.limit_pct ({cal.adapt_limit_pct!r})")
    return array


class _LearnedReader(Reader):
    """Checks a learned file against its calibration."""

    def __init__(self, source, doc):
        super().__init__(source)
        self.doc = doc

    def value(self, key):
        """Checked axis ``key`` ("p_ref" or "N")."""
        return Axis().read(self.doc[key], key, self)


def read_learned(path, cal) -> np.ndarray:
    """Learned table (%) of ``path`` for ``cal``; CalibrationError."""
    doc = read_toml(path, CalibrationError, "learned feedforward correction file")
    reader = _LearnedReader(str(path), doc)
    reader.keys(doc, "", KEYS)
    if doc["format"] != FORMAT:
        reader.fail("format", f"must be {FORMAT!r}, got {doc['format']!r}")
    if doc["version"] != VERSION:
        reader.fail("version", f"must be {VERSION}, got {doc['version']!r}")
    for key, axis in (("p_ref", cal.ff_p_ref), ("N", cal.ff_N)):
        if reader.value(key) != axis:
            reader.fail(key, f"is not the calibration's feedforward.{key} {list(axis)} ({cal.source})")
    limit = cal.adapt_limit_pct
    table = Grid("N", "p_ref", Number(minimum=-limit, maximum=limit)).read(doc["correction"], "correction", reader)
    return np.array(table, dtype=np.float64)


def write_learned(path, cal, table):
    """Write learned table (%) of ``cal`` to ``path`` atomically; the path."""
    table = check_learned(cal, table)
    doc = {"format": FORMAT, "version": VERSION, "p_ref": list(cal.ff_p_ref), "N": list(cal.ff_N),
           "correction": table.tolist()}
    return write_toml(path, doc, COMMENTS, [f"learned feedforward correction for {cal.source} (docs/controller.md)"])


def folded(cal, table):
    """``cal`` with the learned table (%) added to its duties, clipped to u_lo..u_hi."""
    duty = np.clip(np.asarray(cal.ff_duty) + check_learned(cal, table), cal.u_lo, cal.u_hi)
    notes = (cal.notes + "; " if cal.notes else "") + "learned feedforward correction folded into the map"
    return cal.updated({"feedforward": {"duty": duty.tolist()}, "notes": notes})
