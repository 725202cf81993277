"""Decimal mark and thousands separators of text logs.

``1.428`` or ``1,428`` reads either way, so unambiguous cells decide; a file showing both marks,
or none while some cell is ambiguous, is refused: its numbers could be 1000 times off.
"""

import re

from ecuboost.errors import DataFormatError

AMBIGUOUS = {",": re.compile(r"^[-+]?[1-9]\d{0,2},\d{3}$"), ".": re.compile(r"^[-+]?[1-9]\d{0,2}\.\d{3}$")}
DECIMAL = {",": re.compile(r"^[-+]?\d*,\d+([eE][-+]?\d+)?$"), ".": re.compile(r"^[-+]?\d*\.\d+([eE][-+]?\d+)?$")}
GROUPED = {",": re.compile(r"^[-+]?[1-9]\d{0,2}(\.\d{3})+(,\d*)?$"), ".": re.compile(r"^[-+]?[1-9]\d{0,2}(,\d{3})+(\.\d*)?$")}
"""Decimal mark -> a number with thousands grouped by the other mark."""
OTHER = {",": ".", ".": ","}


def _first(cells, pattern, exclude=None):
    """First (line, cell) matching ``pattern`` and not ``exclude``, or None."""
    for line, cell in cells:
        if pattern.match(cell) and not (exclude is not None and exclude.match(cell)):
            return line, cell
    return None


def decimal_mark(path, cells) -> str:
    """',' or '.' of a non-comma-separated log's (line, cell) pairs; DataFormatError if undecided."""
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
    """(cells with thousands separators removed, '.' as mark; mask of cells with the other mark)."""
    other = OTHER[decimal]
    holds_other = cells.str.contains(other, regex=False, na=False).to_numpy()
    grouped = cells.str.match(GROUPED[decimal].pattern, na=False)
    cells = cells.where(~grouped, cells.str.replace(other, "", regex=False))
    if decimal == ",":
        cells = cells.str.replace(",", ".", regex=False)
    return cells, holds_other & ~grouped.to_numpy()
