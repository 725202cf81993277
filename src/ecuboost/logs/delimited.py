"""Delimited text logs: ``,`` ``;`` or tab, decimal comma, units in a row or in the names.

Layout found from the content (docs/logs.md). A last row without line end is left out with a
note: a cut row cannot be told from a whole one.
"""

import csv
import io
import re
from collections import Counter
from dataclasses import dataclass

import numpy as np

from ecuboost.errors import DataFormatError
from ecuboost.logs.numbers import decimal_mark, ungroup
from ecuboost.logs.rawlog import Channel, RawLog, constant

SEPARATORS = ("\t", ";", ",")
SAMPLE_LINES = 60
UNIT_IN_NAME = re.compile(r"^(?P<bare>.*?)\s*[(\[](?P<unit>[^()\[\]]*)[)\]]\s*$")
NUMBER = re.compile(r"^\s*[-+]?(\d+([.,]\d*)?|[.,]\d+)([eE][-+]?\d+)?\s*$")
TIME_NAMES = ("time", "t", "timestamp", "zeit", "time (s)", "time [s]")


@dataclass
class Layout:
    """Where a text log's table starts and how it is written."""

    separator: str
    names_line: int
    units: list
    first_data_line: int
    decimal: str
    width: int


def text_lines(path, data) -> tuple:
    """(lines, ends with a line end) of ``data``."""
    text = decode_text(path, data)
    return text.splitlines(), text.endswith(("\n", "\r"))


def decode_text(path, data):
    """Text of ``data``: UTF-8 (BOM or not), else Windows-1252."""
    data = bytes(data)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        try:
            return data.decode("cp1252")
        except UnicodeDecodeError:
            raise DataFormatError(f"{path}: not a text file") from None


def split(line, separator):
    """Cells of a line, blanks and double quotes stripped."""
    return [cell.strip().strip('"').strip() for cell in line.split(separator)]


def is_number(cell):
    """Whether a cell reads as a number (point or comma)."""
    return bool(NUMBER.match(cell))


def numeric_share(cells):
    """Share of non-empty cells that are numbers (0 if none)."""
    filled = [c for c in cells if c]
    return sum(map(is_number, filled)) / len(filled) if filled else 0.0


def find_layout(path, lines, skip=0):
    """Separator, names row, units row and decimal mark of ``lines`` from index ``skip``."""
    body = [i for i in range(skip, len(lines)) if lines[i].strip() and not lines[i].lstrip().startswith("#")]
    if not body:
        raise DataFormatError(f"{path}: no table found (only empty or '#' lines)")
    sample = body[:SAMPLE_LINES]
    tail = sample[len(sample) // 2:]
    candidates = []
    for rank, separator in enumerate(SEPARATORS):
        counts = [len(lines[i].split(separator)) for i in tail]
        width = max(set(counts), key=counts.count)
        names_at = next((i for i in sample if abs(len(lines[i].split(separator)) - width) <= 1
                         and numeric_share(split(lines[i], separator)) < 0.5), None)
        if width >= 2 and names_at is not None and names_at < tail[0] + 1:
            candidates.append((width, -rank, separator, names_at))
    if not candidates:
        raise DataFormatError(f"{path}: no delimited table with a names row found (tried tab, ';' and ',')")
    width, _, separator, names_at = max(candidates)
    rest = [i for i in body if i > names_at]
    if not rest:
        raise DataFormatError(f"{path}: line {names_at + 1}: a names row but no data rows")
    units = []
    first = split(lines[rest[0]], separator)
    if numeric_share(first) < 0.5:
        units, rest = first, rest[1:]
        if not rest:
            raise DataFormatError(f"{path}: line {names_at + 2}: a units row but no data rows")
    decimal = "."
    if separator != ",":
        probe = [(i + 1, c) for i in rest[:SAMPLE_LINES] for c in split(lines[i], separator)]
        try:
            decimal = decimal_mark(path, probe)
        except DataFormatError:  # undecided on the first rows: every row decides
            decimal = decimal_mark(path, [(i + 1, c) for i in rest for c in split(lines[i], separator)])
    return Layout(separator, names_at, units, rest[0], decimal, width)


def _cells(line, separator) -> int:
    """Cells in a line, quoted separators as text."""
    return line.count(separator) + 1 if '"' not in line else len(next(csv.reader([line], delimiter=separator)))


def _check_rows(path, lines, keep, names, layout, open_end, notes) -> list:
    """Rows ``keep``, a last row cut by the end of file left out (noted).

    Raises at a row shorter than the names row and most rows, or longer than both.
    """
    counts = [_cells(lines[i], layout.separator) for i in keep]
    named = min(len(names) - next((k for k, n in enumerate(reversed(names)) if n), len(names)),
                Counter(counts).most_common(1)[0][0])  # rows that all stop early leave trailing names empty
    ends_file = open_end and keep[-1] == max(i for i, line in enumerate(lines) if line.strip())
    if ends_file and len(keep) > 1:  # its last cell may be cut short ('6456' rpm written as '64'): not data
        notes.append(f"{path}: line {keep[-1] + 1}: the file ends inside this row (no line end after it); left out")
        keep, counts = keep[:-1], counts[:-1]
    short = next((k for k, n in enumerate(counts) if n < named), None)
    if short is not None:
        raise DataFormatError(f"{path}: line {keep[short] + 1}: {counts[short]} cells, the rows around it have "
                              f"{named}; which cell is missing cannot be told")
    wide = max(len(names), Counter(counts).most_common(1)[0][0]) if counts else len(names)
    long = next((k for k, n in enumerate(counts) if n > wide), None)
    if long is not None:
        raise DataFormatError(f"{path}: line {keep[long] + 1}: {counts[long]} cells, the names row has {len(names)}; "
                              f"which cell is extra cannot be told")
    return keep


def read_table(path, lines, layout, kind, fmt, skip_line=None, open_end=False):
    """RawLog of kind ``kind`` from ``lines`` laid out as ``layout``.

    ``open_end``: no final line end (last row may be cut).
    """
    import pandas as pd

    names = split(lines[layout.names_line], layout.separator)
    keep = [i for i in range(layout.first_data_line, len(lines))
            if lines[i].strip() and not (skip_line and skip_line(lines[i]))]
    if not keep:
        raise DataFormatError(f"{path}: no data rows")
    notes = []
    keep = _check_rows(path, lines, keep, names, layout, open_end, notes)
    text = "\n".join(lines[i] for i in keep)
    line_numbers = np.asarray(keep) + 1
    try:
        table = pd.read_csv(io.StringIO(text), sep=layout.separator, header=None, names=range(max(len(names), layout.width)),
                            decimal=layout.decimal, skip_blank_lines=False, engine="c", quotechar='"',
                            index_col=False)
    except pd.errors.ParserError as exc:
        found = re.search(r"Expected (\d+) fields in line (\d+), saw (\d+)", str(exc))
        if found:
            expected, row, seen = (int(g) for g in found.groups())
            raise DataFormatError(f"{path}: line {line_numbers[row - 1]}: {seen} cells, the names row has "
                                  f"{expected}") from None
        raise DataFormatError(f"{path}: unreadable table: {exc}") from None
    raw = RawLog(str(path), kind, fmt, {}, header=f"line {layout.names_line + 1}",
                 row_name=lambda i: f"line {line_numbers[i]}", notes=notes)
    names += [""] * (table.shape[1] - len(names))
    for j, name in enumerate(names):
        column = table[j]
        values = _numeric(path, column, name or f"column {j + 1}", line_numbers, layout.decimal)
        if values is None or (not name and np.isnan(values).all()):
            if name:
                raw.notes.append(f"{path}: column {name!r} holds no numbers; left out")
            continue
        unit = layout.units[j] if j < len(layout.units) else ""
        if not layout.units:
            found = UNIT_IN_NAME.match(name)
            if found and found["bare"]:
                unit = found["unit"].strip()
                raw.aliases.setdefault(found["bare"], name)
        if not name:
            name = f"column {j + 1}"
        if name in raw.channels:
            raise DataFormatError(f"{path}: line {layout.names_line + 1}: channel {name!r} appears twice")
        raw.add(Channel(name, unit, constant(values)))
    raw.time_channel = next((n for n in raw.names() if n.lower() in TIME_NAMES), "")
    return raw


def _numeric(path, column, name, line_numbers, decimal):
    """Column as float64, None if no number; raise naming the first bad cell."""
    import pandas as pd

    if pd.api.types.is_numeric_dtype(column.dtype):
        return column.to_numpy(dtype=np.float64, na_value=np.nan)
    cells, foreign = ungroup(column.astype("string").str.strip(), decimal)
    values = pd.to_numeric(cells, errors="coerce").to_numpy(dtype=np.float64, na_value=np.nan)
    filled = cells.notna().to_numpy() & (cells.fillna("") != "").to_numpy()
    bad = filled & np.isnan(values) & ~cells.str.lower().isin(["nan", "-nan", "na"]).fillna(False).to_numpy()
    bad |= foreign
    values[foreign] = np.nan
    if not bad.any():
        return values
    if np.isfinite(values).sum() == 0:
        return None
    i = int(np.flatnonzero(bad)[0])
    raise DataFormatError(f"{path}: line {line_numbers[i]}, column {name!r}: {column.iloc[i]!r} is not a number")


def read_delimited(path, data, kind="delimited", fmt="delimited text"):
    """RawLog of a delimited text log's bytes ``data``."""
    lines, ends = text_lines(path, data)
    return read_table(path, lines, find_layout(path, lines), kind, fmt, open_end=not ends)
