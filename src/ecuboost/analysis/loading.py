"""Load any log onto a uniform time grid in schema units; NaNs and gaps interpolated and masked out of every fit."""

import math
from dataclasses import dataclass, field

import numpy as np

from ecuboost.analysis.noise import moving_noise
from ecuboost.errors import DataFormatError, shown
from ecuboost.logs import read_log
from ecuboost.measured import ColumnAccess, mask_unreadable


@dataclass(frozen=True)
class Part:
    """One record of a Dataset: source, samples start..stop, held out or not."""

    source: str
    start: int
    stop: int
    heldout: bool = False


@dataclass
class Dataset(ColumnAccess):
    """Columns (schema units) on a uniform grid t (s) at fs_hz with a validity mask; records end to end."""

    columns: dict
    fs_hz: float
    source: str
    valid: np.ndarray
    warnings: list = field(default_factory=list)
    frames: dict = field(default_factory=dict)
    parts: tuple = ()
    """The records end to end (Part); empty: one record."""
    estimated: dict = field(default_factory=dict)
    """Columns the analysis estimated from others: column -> how."""
    sample_noise: dict = field(default_factory=dict)
    """Column -> white noise std (signal units) on its logged samples, before resampling smoothed it."""

    def noise(self, name):
        """White noise (signal units) of ``name``: logged samples', else the grid's."""
        return self.sample_noise[name] if name in self.sample_noise else moving_noise(self[name])

    def records(self):
        """The records as Parts."""
        return self.parts or (Part(self.source, 0, len(self)),)

    def heldout_mask(self) -> np.ndarray:
        """Samples of held-out records."""
        mask = np.zeros(len(self), dtype=bool)
        for part in self.records():
            mask[part.start:part.stop] = part.heldout
        return mask

    def since_record_start(self) -> np.ndarray:
        """Time (s) since each sample's record start."""
        out = np.empty(len(self))
        for part in self.records():
            out[part.start:part.stop] = self["t"][part.start:part.stop] - self["t"][part.start]
        return out


def combine(training, heldout=()) -> Dataset:
    """``training`` then ``heldout`` end to end on the first one's grid; columns all records share, with a warning."""
    records = list(training) + list(heldout)
    if len(records) == 1:
        return records[0]
    dt = 1.0 / records[0].fs_hz
    names = [n for n in records[0].columns if all(n in r for r in records)]
    warnings = [w for r in records for w in r.warnings]
    dropped = sorted({n for r in records for n in r.columns} - set(names))
    if dropped:
        warnings.append(f"columns {dropped} are not in every record; left out")
    columns = {n: [] for n in names}
    valid, parts, start, t_next = [], [], 0, 0.0
    for i, r in enumerate(records):
        t = r["t"] - r["t"][0]
        grid = np.arange(int(math.floor(t[-1] / dt + 1e-9)) + 1) * dt
        for n in names:
            columns[n].append(t_next + grid if n == "t" else np.interp(grid, t, r[n]))
        j = np.clip(np.searchsorted(t, grid), 1, t.size - 1)
        near = np.minimum(np.abs(t[j] - grid), np.abs(t[j - 1] - grid)) <= 0.5 / r.fs_hz + 1e-9
        valid.append(near & (np.interp(grid, t, r.valid.astype(float)) > 0.999))
        parts.append(Part(r.source, start, start + grid.size, i >= len(training)))
        start += grid.size
        t_next += grid[-1] + dt
    source = " + ".join(r.source for r in training)
    sizes = np.array([len(r) for r in records], dtype=float)
    noise = {n: float(np.sqrt(np.average([r.noise(n) ** 2 for r in records], weights=sizes)))
             for n in names if n != "t"}
    return Dataset({n: np.concatenate(c) for n, c in columns.items()}, 1.0 / dt, source, np.concatenate(valid),
                   warnings, {}, tuple(parts), sample_noise=noise)


def load(path, dbc=None, channels=None, record=None, signals=None) -> Dataset:
    """Read a log (channel map, K-th record, DBC/signals for bus logs) into a Dataset."""
    measured = read_log(path, channels=channels, record=record, dbc=dbc, signals=signals)
    data = prepare(measured.columns, measured.source)
    data.warnings[:0] = measured.warnings
    data.frames = measured.info.get("frames", {})
    return data


def prepare(raw, source) -> Dataset:
    """Dataset of ``columns`` resampled onto a uniform grid, NaNs/gaps masked, with warnings."""
    columns = {name: np.asarray(col, dtype=np.float64) for name, col in raw.items()}
    warnings = mask_unreadable(columns, source)  # one impossible sample must not decide the analysis
    t = columns["t"]
    if t.size < 10:
        raise DataFormatError(f"{source}: only {t.size} samples, need at least 10")
    steps = np.diff(t)
    if np.any(steps <= 0):
        i = int(np.flatnonzero(steps <= 0)[0]) + 1
        raise DataFormatError(f"{source}: sample {i}: time {shown(t[i])} s does not increase (previous {shown(t[i - 1])} s)")
    dt = float(np.median(steps))
    valid = np.ones(t.size, dtype=bool)
    noise = {name: moving_noise(col[np.isfinite(col)]) for name, col in columns.items() if name != "t"}
    if np.any(np.abs(steps - dt) > 0.1 * dt):
        gaps = int(np.sum(steps > 1.5 * dt))
        grid = t[0] + dt * np.arange(int(math.floor((t[-1] - t[0]) / dt + 1e-9)) + 1)
        j = np.clip(np.searchsorted(t, grid), 1, t.size - 1)
        near = np.minimum(np.abs(t[j] - grid), np.abs(t[j - 1] - grid))
        valid = near <= 0.5 * dt
        for name in list(columns):
            if name != "t":
                columns[name] = np.interp(grid, t, columns[name])
        columns["t"] = grid
        warnings.append(f"{source}: irregular time ({gaps} gaps over {1.5 * dt:.4g} s): resampled to "
                        f"{1 / dt:.4g} Hz, {int(np.sum(~valid))} interpolated samples masked")
    for name in [n for n in columns if n != "t"]:
        col = columns[name]
        bad = ~np.isfinite(col)
        if bad.all():
            del columns[name]
            warnings.append(f"{source}: column {name!r} has no finite value; treated as missing")
        elif bad.any():
            good = np.flatnonzero(~bad)
            columns[name] = np.interp(columns["t"], columns["t"][good], col[good])
            valid &= ~bad
            warnings.append(f"{source}: column {name!r}: {int(bad.sum())} NaN samples interpolated and masked")
    return Dataset(columns, 1.0 / dt, source, valid, warnings,
                   sample_noise={name: noise[name] for name in columns if name != "t"})
