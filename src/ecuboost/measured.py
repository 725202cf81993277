"""The measured-data CSV schema shared by simulation, replay, bench, identification and analysis.

Columns and units: README. Extras pass through; empty or ``nan`` cells are NaN (not in ``t``).
"""

import csv
import io
import math
import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ecuboost.atomicfile import atomic_path
from ecuboost.errors import DataFormatError, shown
from ecuboost.inputfile import check_regular
from ecuboost.units import QUANTITY_UNITS

SCHEMA_COLUMNS = ("t", "N", "wg_dc", "p_ic", "p_amb", "T_amb", "m_air", "throttle", "p_ref", "p_wg", "wg_pos", "p_ac",
                  "p_bc", "p_im", "w_tc")
"""Every schema column, in the order columns are written."""
SCHEMA_UNITS = {column: QUANTITY_UNITS[column] for column in SCHEMA_COLUMNS}
"""Every schema column and its unit (ecuboost.units.QUANTITY_UNITS), in the order columns are written."""


EMPTY_NAN = re.compile(r"(?<![^,\n])nan(?=[,\n])")
"""A written 'nan' cell, to be left empty."""


PRESSURE_COLUMNS = ("p_ic", "p_amb", "p_ref", "p_wg", "p_ac", "p_bc", "p_im")
"""The schema's pressure columns (kPa)."""
READABLE = {
    "N": (0.0, 20000.0), "wg_dc": (0.0, 100.0), "T_amb": (200.0, 350.0), "m_air": (0.0, 5.0),
    "throttle": (0.0, 100.0), "wg_pos": (-20.0, 120.0), "w_tc": (0.0, 50000.0),
    **{name: (1.0, 1000.0) for name in PRESSURE_COLUMNS},
}
"""Sensor read range per column (SCHEMA_UNITS); outside is a fault. wg_pos spans -20..120 %: a biased
position sensor reads past the ends, and those samples tell its bias from the opening pressure."""


PHYSICAL = {"N": (0.0, math.inf), "T_amb": (0.0, math.inf), "w_tc": (0.0, math.inf), "wg_dc": (0.0, 100.0),
            **{name: (0.0, math.inf) for name in PRESSURE_COLUMNS}}
"""Physically possible range per column (SCHEMA_UNITS); outside is no measurement at all."""


def mask_unreadable(columns, source, row=None, limits=None, what="beyond what the sensor can read") -> list:
    """Samples outside ``limits`` (READABLE) set to NaN in place; a warning per column."""
    row = row or (lambda i: f"sample {i + 1}")
    warnings = []
    for name, (low, high) in (READABLE if limits is None else limits).items():
        if name not in columns:
            continue
        column = np.asarray(columns[name], dtype=np.float64)
        beyond = np.isfinite(column) & ((column < low) | (column > high))
        if beyond.any():
            first = int(np.flatnonzero(beyond)[0])
            columns[name] = np.where(beyond, np.nan, column)
            warnings.append(f"{source}: column {name!r}: {int(beyond.sum())} samples {what} "
                            f"[{low:g}, {high:g}] masked (first: {row(first)}, {shown(column[first])})")
    return warnings


class ColumnAccess:
    """Mapping-style access to ``columns`` (equal-length float64 arrays, ``t`` among them)."""

    def __getitem__(self, name):
        """Column ``name``."""
        return self.columns[name]

    def __contains__(self, name):
        """Whether column ``name`` is present."""
        return name in self.columns

    def __len__(self):
        """Row count."""
        return len(self.columns["t"])


@dataclass(frozen=True)
class MeasuredData(ColumnAccess):
    """Columns of one measured-data file (float64, SCHEMA_UNITS), their origin, records, notes."""

    columns: dict
    source: str
    origin: dict = field(default_factory=dict)
    records: tuple = ()
    warnings: tuple = ()
    info: dict = field(default_factory=dict)


def _parse_cell(text):
    """Float of a CSV cell; empty or 'nan' is NaN; ValueError otherwise."""
    text = text.strip()
    return math.nan if text == "" else float(text)


def _locate_bad_cell(path, header, problem):
    """DataFormatError naming the first unreadable line and column (else ``problem``)."""
    with open(path, newline="") as handle:
        reader = csv.reader(handle)
        next(reader)
        for line_no, row in enumerate(reader, start=2):
            if len(row) != len(header):
                raise DataFormatError(f"{path}: line {line_no}: {len(row)} cells, header has {len(header)}")
            for name, cell in zip(header, row):
                try:
                    _parse_cell(cell)
                except ValueError:
                    raise DataFormatError(
                        f"{path}: line {line_no}, column {name!r}: {cell!r} is not a number"
                    ) from None
    raise DataFormatError(f"{path}: unreadable numeric data ({problem})")


def read_measured(path, required=("t",)) -> MeasuredData:
    """Read a measured-data CSV; DataFormatError naming file, line and column."""
    path = Path(path)
    check_regular(path, DataFormatError)
    try:
        return _read_table(path, required)
    except FileNotFoundError:
        raise DataFormatError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise DataFormatError(f"{path}: is a directory, expected a CSV file") from None
    except OSError as exc:
        raise DataFormatError(f"{path}: cannot read: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise DataFormatError(f"{path}: not a text CSV file (not UTF-8)") from None
    except csv.Error as exc:
        raise DataFormatError(f"{path}: not a CSV file: {exc}") from None


def _read_table(path, required) -> MeasuredData:
    """read_measured's parse; OSError, UnicodeDecodeError, csv.Error pass through."""
    with open(path, newline="") as handle:
        header = [name.strip() for name in next(csv.reader(handle), [])]
    if not header:
        raise DataFormatError(f"{path}: empty file, expected a header line")
    duplicates = sorted({name for name in header if header.count(name) > 1})
    if duplicates:
        raise DataFormatError(f"{path}: line 1: duplicate columns {duplicates}")
    missing = [name for name in required if name not in header]
    if missing:
        raise DataFormatError(f"{path}: line 1: missing required columns {missing} (have {header})")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # an empty body is reported below
            try:  # numpy's own parser; empty cells (NaN) need the per-cell converter
                table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2, dtype=np.float64, quotechar='"')
            except ValueError:
                table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2, dtype=np.float64, quotechar='"',
                                   converters=_parse_cell)
    except UnicodeDecodeError:
        raise
    except ValueError as exc:
        _locate_bad_cell(path, header, exc)
    if table.size == 0:
        raise DataFormatError(f"{path}: no data rows")
    if table.shape[1] != len(header):
        _locate_bad_cell(path, header, "column count")
    columns = {name: np.ascontiguousarray(table[:, j]) for j, name in enumerate(header)}
    if "t" in columns:
        _check_time(columns["t"], path)
    return MeasuredData(columns, str(path))


def _check_time(t, path):
    """DataFormatError naming the line where ``t`` (s) is non-finite or not increasing."""
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        raise DataFormatError(f"{path}: line {bad[0] + 2}, column 't': time is {t[bad[0]]}, must be finite")
    back = np.flatnonzero(np.diff(t) <= 0)
    if back.size:
        i = back[0] + 1
        raise DataFormatError(
            f"{path}: line {i + 2}, column 't': time {shown(t[i])} s does not increase (previous {shown(t[i - 1])} s)"
        )


def write_measured(path, columns: dict) -> None:
    """Write ``columns`` (schema units) to CSV, schema columns first, NaN as empty."""
    names = [n for n in SCHEMA_UNITS if n in columns] + [n for n in columns if n not in SCHEMA_UNITS]
    lengths = {len(np.asarray(columns[n])) for n in names}
    if len(lengths) != 1:
        raise ValueError(f"columns differ in length: { {n: len(columns[n]) for n in names} }")
    table = np.column_stack([np.asarray(columns[n], dtype=np.float64) for n in names])
    with atomic_path(path) as temporary:
        if not np.isnan(table).any():
            np.savetxt(temporary, table, delimiter=",", header=",".join(names), comments="", fmt="%.9g")
            return
        text = io.StringIO()
        np.savetxt(text, table, delimiter=",", header=",".join(names), comments="", fmt="%.9g")
        temporary.write_text(EMPTY_NAN.sub("", text.getvalue()))
