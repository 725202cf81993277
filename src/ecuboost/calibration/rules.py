"""Calibration value rules: ``read`` (checked), ``to_toml``, ``pack``, ``text`` (docs).

Bounds: numbers, other fields' dotted keys, or :class:`Reciprocal`.
"""

import math
import numbers
import operator
from dataclasses import dataclass

from ecuboost.errors import CalibrationError, shown

class Reader:
    """Base reader: ``fail`` raises CalibrationError naming file and dotted key."""

    def __init__(self, source):
        self.source = str(source)

    def fail(self, key, text):
        """Raise CalibrationError for ``key``."""
        raise CalibrationError(f"{self.source}: {key}: {text}")

    def keys(self, table, prefix, required, optional=()):
        """Check ``table`` has every ``required`` key and none beyond ``optional``."""
        if not isinstance(table, dict):
            self.fail(prefix.rstrip("."), "must be a table")
        for key in required:
            if key not in table:
                self.fail(prefix + key, "missing key")
        for key in table:
            if key not in required and key not in optional:
                self.fail(prefix + key, f"unknown key (allowed: {', '.join(required + optional)})")


_COMPARE = {">=": operator.ge, "<=": operator.le, ">": operator.gt, "<": operator.lt}
_DOCS_OP = {">=": "≥", "<=": "≤", ">": ">", "<": "<"}


@dataclass(frozen=True)
class Reciprocal:
    """Bound 1/value of another field (1/Ts)."""

    key: str

    def resolve(self, reader):
        """(value, label) of the bound."""
        value = 1.0 / reader.value(self.key)
        return value, f"1/{self.key} ({shown(value)})"

    def __str__(self):
        return f"1/`{self.key}`"


def _resolve(bound, reader):
    """(value, label) of a bound."""
    if isinstance(bound, str):
        value = reader.value(bound)
        return value, f"{bound} ({shown(value)})"
    if isinstance(bound, Reciprocal):
        return bound.resolve(reader)
    return bound, repr(bound)


def _doc_bound(bound):
    """Docs text of a bound."""
    if isinstance(bound, str):
        return f"`{bound}`"
    return f"{bound:g}" if isinstance(bound, float) else str(bound)


@dataclass(frozen=True)
class Number:
    """Finite number, optionally bounded; ``off_at_inf``: +inf accepted (limit off)."""

    minimum: object = None
    maximum: object = None
    above: object = None
    below: object = None
    off_at_inf: bool = False

    def limits(self):
        """(operator, bound) of each bound set."""
        for op, bound in ((">=", self.minimum), ("<=", self.maximum), (">", self.above), ("<", self.below)):
            if bound is not None:
                yield op, bound

    def read(self, raw, key, reader):
        """``raw`` as a float within bounds."""
        if isinstance(raw, bool) or not isinstance(raw, numbers.Real):
            reader.fail(key, f"must be a number, got {shown(raw)}")
        value = float(raw)
        if self.off_at_inf and value == math.inf:
            return value
        if not math.isfinite(value):
            reader.fail(key, f"must be finite, got {shown(value)}")
        for op, bound in self.limits():
            limit, label = _resolve(bound, reader)
            if not _COMPARE[op](value, limit):
                reader.fail(key, f"must be {op} {label}, got {shown(value)}")
        return value

    def to_toml(self, value):
        """Value as written."""
        return value

    def pack(self, value):
        """Packed floats."""
        return [value]

    def text(self):
        """Docs rule text."""
        limits = dict(self.limits())
        if self.off_at_inf:
            return Number(self.minimum, self.maximum, self.above, self.below).text() + " or `inf` (off)"
        if not limits:
            return "any number"
        if ">=" in limits and "<=" in limits:
            return f"{_doc_bound(limits.pop('>='))} … {_doc_bound(limits.pop('<='))}"
        return ", ".join(f"{_DOCS_OP[op]} {_doc_bound(bound)}" for op, bound in limits.items())


@dataclass(frozen=True)
class Numbers:
    """Non-empty list of numbers bounded as ``item``."""

    item: Number = Number()

    def read(self, raw, key, reader):
        """Tuple of floats."""
        if not isinstance(raw, (list, tuple)) or not raw:
            reader.fail(key, f"must be a non-empty list of numbers, got {shown(raw)}")
        return tuple(self.item.read(v, f"{key}[{i}]", reader) for i, v in enumerate(raw))


class _Listed:
    """Tuple-valued rules, written as a list, packed as is."""

    def to_toml(self, value):
        """Value as a list."""
        return list(value)

    def pack(self, value):
        """Packed floats."""
        return list(value)


@dataclass(frozen=True)
class Axis(_Listed):
    """Table axis: strictly increasing numbers."""

    def read(self, raw, key, reader):
        """Tuple of floats."""
        axis = Numbers().read(raw, key, reader)
        for i in range(1, len(axis)):
            if axis[i] <= axis[i - 1]:
                word = "duplicate" if axis[i] == axis[i - 1] else "unsorted"
                reader.fail(key, f"axis must be strictly increasing ({word} value {shown(axis[i])} at index {i})")
        return axis

    def length(self, value):
        """Packed table length."""
        return len(value)

    def text(self):
        """Docs rule text."""
        return "axis, strictly increasing"


@dataclass(frozen=True)
class Span(_Listed):
    """Range ``[lo, hi]``, lo < hi."""

    def read(self, raw, key, reader):
        """(lo, hi)."""
        pair = Numbers().read(raw, key, reader)
        if len(pair) != 2 or pair[0] >= pair[1]:
            reader.fail(key, f"must be [lo, hi] with lo < hi, got {shown(raw)}")
        return pair

    def text(self):
        """Docs rule text."""
        return "`[lo, hi]`, lo < hi"


@dataclass(frozen=True)
class Gain:
    """Gain ``value`` per ``N`` (rpm); scalar: ``N == ()``."""

    N: tuple
    value: tuple

    @property
    def is_scalar(self) -> bool:
        """Whether independent of N."""
        return not self.N


@dataclass(frozen=True)
class GainRule:
    """Number or ``{N = [...], value = [...]}`` over N (rpm)."""

    item: Number = Number(minimum=0.0)

    def read(self, raw, key, reader):
        """Value as a Gain."""
        if isinstance(raw, dict):
            reader.keys(raw, key + ".", ("N", "value"))
            axis = Axis().read(raw["N"], key + ".N", reader)
            values = Numbers(self.item).read(raw["value"], key + ".value", reader)
            if len(values) != len(axis):
                reader.fail(key + ".value", f"has {len(values)} entries, {key}.N has {len(axis)}")
            return Gain(axis, values)
        return Gain((), (self.item.read(raw, key, reader),))

    def to_toml(self, value):
        """Number or {N, value} table."""
        return value.value[0] if value.is_scalar else {"N": list(value.N), "value": list(value.value)}

    def pack(self, value):
        """N axis (rpm; 0 for a scalar) then values."""
        return list(value.N or (0.0,)) + list(value.value)

    def length(self, value):
        """Entries per axis."""
        return len(value.value)

    def text(self):
        """Docs rule text."""
        return f"{self.item.text()}; a number or `{{ N = [...], value = [...] }}` over N (rpm)"


@dataclass(frozen=True)
class Grid:
    """Table with a row per entry of axis ``rows``, a column per entry of ``columns``."""

    rows: str
    columns: str
    cell: Number

    def read(self, raw, key, reader):
        """Tuple of row tuples."""
        n_rows, n_columns = len(reader.value(self.rows)), len(reader.value(self.columns))
        if not isinstance(raw, (list, tuple)) or len(raw) != n_rows:
            got = len(raw) if isinstance(raw, (list, tuple)) else repr(raw)
            reader.fail(key, f"must have one row per {self.rows} entry ({n_rows}), got {got}")
        table = []
        for i, row in enumerate(raw):
            row = Numbers(self.cell).read(row, f"{key}[{i}]", reader)
            if len(row) != n_columns:
                reader.fail(f"{key}[{i}]", f"has {len(row)} columns, {self.columns} has {n_columns}")
            table.append(row)
        return tuple(table)

    def to_toml(self, value):
        """List of row lists."""
        return [list(row) for row in value]

    def pack(self, value):
        """Cells row-major."""
        return [cell for row in value for cell in row]

    def length(self, value):
        """Cell count."""
        return len(value) * len(value[0])

    def text(self):
        """Docs rule text."""
        return f"one row per `{self.rows}`, one column per `{self.columns}`, each {self.cell.text()}"


@dataclass(frozen=True)
class Flag:
    """Boolean, packed 1.0 / 0.0."""

    def read(self, raw, key, reader):
        """The boolean."""
        if not isinstance(raw, bool):
            reader.fail(key, f"must be true or false, got {shown(raw)}")
        return raw

    def to_toml(self, value):
        """The boolean."""
        return value

    def pack(self, value):
        """Packed float."""
        return [1.0 if value else 0.0]

    def text(self):
        """Docs rule text."""
        return "`true` or `false`"


@dataclass(frozen=True)
class Text:
    """Free text."""

    def read(self, raw, key, reader):
        """The string."""
        if not isinstance(raw, str):
            reader.fail(key, "must be a string")
        return raw

    def to_toml(self, value):
        """The string."""
        return value

    def text(self):
        """Docs rule text."""
        return "text"
