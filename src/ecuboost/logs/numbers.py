"""Numbers in text logs: which decimal mark a file uses, and thousands separators read or refused.

A log written with a decimal comma may group thousands with points (``1.428`` is 1428 rpm), one
written with a decimal point may group them with commas (``1,428``). A cell like those, with one
to three digits before the mark and exactly three after, reads either way, so the file's mark is
decided by the cells that do not: ``0,5`` or ``14,75`` (comma), ``0.5`` or ``14.75`` (point).
A file whose cells show both marks, or none while some cell is ambiguous, is refused naming the
cell: read either way, its numbers could be a thousand times off.
"""

import re

from ecuboost.errors import DataFormatError

AMBIGUOUS = {",": re.compile(r"^[-+]?[1-9]\d{0,2},\d{3}$"), ".": re.compile(r"^[-+]?[1-9]\d{0,2}\.\d{3}$")}
DECIMAL = {",": re.compile(r"^[-+]?\d*,\d+([eE][-+]?\d+)?$"), ".": re.compile(r"^[-+]?\d*\.\d+([eE][-+]?\d+)?$")}
GROUPED = {",": re.compile(r"^[-+]?[1-9]\d{0,2}(\.\d{3})+(,\d*)?$"), ".": re.compile(r"^[-+]?[1-9]\d{0,2}(,\d{3})+(\.\d*)?$")}
"""Decimal mark -> a number with thousands grouped by the other mark."""
OTHER = {",": ".", ".": ","}


def _first(cells, pattern, exclude=None):
    """Return the first (line, cell) of ``cells`` matching ``pattern`` (and not ``exclude``), or None."""
    for line, cell in cells:
        if pattern.match(cell) and not (exclude is not None and exclude.match(cell)):
            return line, cell
    return None


def decimal_mark(path, cells) -> str:
    """Return ',' or '.', the decimal mark of a non-comma-separated log from its (line number, cell) pairs.

    Raise DataFormatError naming the line if the cells show both marks, or none and one is ambiguous."""
    shown = {mark: _first(cells, DECIMAL[mark], AMBIGUOUS[mark]) for mark in DECIMAL}
    if shown[","] and shown["."]:
        (lc, comma), (lp, point) = shown[","], shown["."]
        raise DataFormatError(f"{path}: line {lc} writes {comma!r} with a decimal comma, line {lp} {point!r} with a "
                              f"decimal point: one file, one decimal mark")
    for mark in DECIMAL:
        if shown[mark]:
            return mark
    for mark in DECIMAL:
        doubt = _first(cells, AMBIGUOUS[mark])
        if doubt:
            value = doubt[1].lstrip("+-").replace(mark, "")
            raise DataFormatError(f"{path}: line {doubt[0]}: {doubt[1]!r} reads as {doubt[1].replace(',', '.')} or "
                                  f"as {value} (thousands separator), and no cell of the file shows its decimal mark")
    return "."


def ungroup(cells, decimal) -> tuple:
    """Return (string cells (pandas) with thousands grouped by the other mark taken out and '.' as the mark,
    mask of the cells holding the other mark otherwise: not numbers of this file)."""
    other = OTHER[decimal]
    holds_other = cells.str.contains(other, regex=False, na=False).to_numpy()
    grouped = cells.str.match(GROUPED[decimal].pattern, na=False)
    cells = cells.where(~grouped, cells.str.replace(other, "", regex=False))
    if decimal == ",":
        cells = cells.str.replace(",", ".", regex=False)
    return cells, holds_other & ~grouped.to_numpy()
