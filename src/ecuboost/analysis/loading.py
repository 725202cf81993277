"""Load measured data (CSV or CAN bus log) onto a uniform time grid, in schema units, with warnings.

CSV files go through :func:`ecuboost.measured.read_measured`; ``.blf`` / ``.asc`` logs through
``can.LogReader`` and the DBC (cantools), signals named like schema columns. Pressures given in
bar or Pa are detected by magnitude and converted; NaNs and time gaps are interpolated and the
affected samples masked out of every fit and statistic.
"""

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ecuboost.can.database import default_dbc_path
from ecuboost.errors import DataFormatError
from ecuboost.measured import SCHEMA_UNITS, ColumnAccess, read_measured

PRESSURES = ("p_ic", "p_amb", "p_ref", "p_wg", "p_ac", "p_bc", "p_im")
KPA_RANGE = (20.0, 1000.0)
"""Median magnitudes (kPa) accepted as kPa; bar and Pa are recognised by factors of 100 and 1000."""


@dataclass(frozen=True)
class Part:
    """One record inside a Dataset: its source, sample range start..stop and whether it is held out."""

    source: str
    start: int
    stop: int
    heldout: bool = False


@dataclass
class Dataset(ColumnAccess):
    """Columns (float64 arrays, schema units) on a uniform grid t (s) at fs_hz, with a validity mask; records end to end."""

    columns: dict
    fs_hz: float
    source: str
    valid: np.ndarray
    warnings: list = field(default_factory=list)
    frames: dict = field(default_factory=dict)
    parts: tuple = ()
    """The records end to end (Part); empty: one record."""

    def records(self):
        """The records as Parts (one covering everything when the dataset is one record)."""
        return self.parts or (Part(self.source, 0, len(self)),)

    def heldout_mask(self) -> np.ndarray:
        """Samples of records given as held-out data."""
        mask = np.zeros(len(self), dtype=bool)
        for part in self.records():
            mask[part.start:part.stop] = part.heldout
        return mask

    def since_record_start(self) -> np.ndarray:
        """Time (s) of every sample since the start of its record."""
        out = np.empty(len(self))
        for part in self.records():
            out[part.start:part.stop] = self["t"][part.start:part.stop] - self["t"][part.start]
        return out


def combine(training, heldout=()) -> Dataset:
    """One Dataset of the ``training`` then the ``heldout`` Datasets end to end on the first one's time step.

    Only the columns every record has are kept (a warning names the others); a record at another rate
    is interpolated onto the grid, samples with no own sample within half its step masked.
    """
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
    return Dataset({n: np.concatenate(c) for n, c in columns.items()}, 1.0 / dt, source, np.concatenate(valid),
                   warnings, {}, tuple(parts))


def sniff(path):
    """Return 'blf', 'asc', 'mf4' or 'csv' from the first bytes of ``path``, or None if it is none of them."""
    with open(path, "rb") as handle:
        head = handle.read(4096)
    if head.startswith(b"LOGG"):
        return "blf"
    if head.startswith(b"MDF     4."):
        return "mf4"
    try:
        text = head.decode("ascii")
    except UnicodeDecodeError:
        return None
    lowered = text.lower()
    if "base hex" in lowered or lowered.startswith("date "):
        return "asc"
    first = text.splitlines()[0] if text else ""
    if "," in first and "t" in [cell.strip() for cell in first.split(",")]:
        return "csv"
    return None


def load(path, dbc=None) -> Dataset:
    """Load a measured-data CSV or a .blf/.asc/.mf4 bus log (decoded with ``dbc``) into a Dataset; raise DataFormatError."""
    path = Path(path)
    if not path.is_file():
        raise DataFormatError(f"{path}: no such file")
    kind = path.suffix.lower().lstrip(".")
    if kind not in ("csv", "blf", "asc", "mf4"):
        raise DataFormatError(f"{path}: unknown extension {path.suffix!r}, expected .csv, .blf, .asc or .mf4")
    content = sniff(path)
    if content != kind:
        found = f"a {content} file" if content else "neither CSV nor a CAN log"
        raise DataFormatError(f"{path}: extension says {kind} but the content is {found}")
    if kind == "csv":
        raw = read_measured(path).columns
        frames = {}
    else:
        raw, frames = read_log(path, dbc)
    return prepare(raw, str(path), frames)


def read_log(path, dbc):
    """Decode a .blf/.asc/.mf4 bus log with ``dbc`` (default: the shipped DBC) into schema columns; return (columns, frame counts)."""
    import can
    import cantools

    if dbc is None:
        dbc = default_dbc_path()
    try:
        db = cantools.database.load_file(str(dbc))
    except (OSError, cantools.database.UnsupportedDatabaseFormatError) as exc:
        raise DataFormatError(f"{dbc}: cannot load the DBC: {exc}") from None
    known = {m.frame_id: m for m in db.messages}
    series = {}
    counts = {"decoded": 0, "unknown_id": 0, "undecodable": 0}
    unknown_ids = set()
    try:
        for index, msg in enumerate(can.LogReader(str(path))):
            spec = known.get(msg.arbitration_id)
            if spec is None or msg.is_error_frame or msg.is_remote_frame:
                counts["unknown_id"] += 1
                unknown_ids.add(msg.arbitration_id)
                continue
            try:
                values = spec.decode(bytes(msg.data), decode_choices=False)
            except Exception:  # cantools raises several types for short or malformed payloads
                counts["undecodable"] += 1
                continue
            counts["decoded"] += 1
            for name, value in values.items():
                if name in SCHEMA_UNITS or name in ("u_ff", "P", "I", "D", "u"):
                    series.setdefault(name, ([], []))
                    series[name][0].append(msg.timestamp)
                    series[name][1].append(float(value))
    except (OSError, ValueError, EOFError) as exc:
        raise DataFormatError(f"{path}: unreadable log after frame {counts['decoded']}: {exc}") from None
    if not series:
        raise DataFormatError(f"{path}: no frame decoded with {dbc} ({counts['unknown_id']} unknown-ID frames)")
    counts["unknown_ids"] = sorted(unknown_ids)
    return _grid_from_series(path, series), counts


def _grid_from_series(path, series):
    """Hold each decoded signal's last value on the grid of its most frequent signal's timestamps."""
    t0 = min(times[0] for times, _ in series.values())
    base = max(series, key=lambda name: len(series[name][0]))
    t_grid = np.asarray(series[base][0]) - t0
    columns = {"t": t_grid}
    for name, (times, values) in series.items():
        times = np.asarray(times) - t0
        order = np.argsort(times, kind="stable")
        idx = np.searchsorted(times[order], t_grid, side="right") - 1
        col = np.asarray(values)[order][np.clip(idx, 0, None)]
        columns[name] = np.where(idx >= 0, col, np.nan)
    return columns


def prepare(raw, source, frames=None) -> Dataset:
    """Convert units, resample onto a uniform grid and mask NaNs/gaps; return a Dataset with warnings."""
    warnings = []
    columns = {name: np.asarray(col, dtype=np.float64) for name, col in raw.items()}
    t = columns["t"]
    if t.size < 10:
        raise DataFormatError(f"{source}: only {t.size} samples, need at least 10")
    _convert_units(columns, source, warnings)
    steps = np.diff(t)
    if np.any(steps <= 0):
        i = int(np.flatnonzero(steps <= 0)[0]) + 1
        raise DataFormatError(f"{source}: sample {i}: time {t[i]!r} s does not increase (previous {t[i - 1]!r} s)")
    dt = float(np.median(steps))
    valid = np.ones(t.size, dtype=bool)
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
    return Dataset(columns, 1.0 / dt, source, valid, warnings, frames or {})


def _convert_units(columns, source, warnings):
    """Scale pressure columns given in bar or Pa to kPa (warning), refuse magnitudes that fit no unit."""
    for name in PRESSURES:
        if name not in columns:
            continue
        finite = columns[name][np.isfinite(columns[name])]
        if finite.size == 0:
            continue
        level = float(np.median(np.abs(finite)))
        for factor, unit in ((1.0, "kPa"), (100.0, "bar"), (1e-3, "Pa")):
            if KPA_RANGE[0] <= level * factor <= KPA_RANGE[1]:
                break
        else:
            raise DataFormatError(f"{source}: column {name!r}: median {level:.4g} fits none of kPa, bar, Pa")
        if factor != 1.0:
            columns[name] = columns[name] * factor
            warnings.append(f"{source}: column {name!r} looks like {unit} (median {level:.4g}); converted to kPa")
