"""Channel maps: TOML saying how a log's channels become schema columns (format: docs/logs.md).

Built-in maps (``ecuboost/data/maps``) carry a ``[match]`` table; the first matching one is used.
"""

import math
import re
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

from ecuboost import units
from ecuboost.errors import ChannelMapError
from ecuboost.measured import SCHEMA_UNITS
from ecuboost.tomlfile import read_toml

COLUMN_NAME = re.compile(r'^[^,"\r\n\s](?:[^,"\r\n]*[^,"\r\n\s])?$')
"""What a column name may be: the measured-data CSV writes it as a header cell, unquoted."""
MAX_FACTOR = 1e12
"""Largest scale or offset a map may give: beyond it no logged unit is meant, only overflow."""
COLUMN_KEYS = {"channel", "unit", "gauge", "scale", "offset", "missing", "optional"}
CONSTANT_KEYS = {"value", "unit"}
TABLES = {"columns", "constants", "match"}


@dataclass(frozen=True)
class ColumnSpec:
    """One column from a channel: candidates, unit (None = the file's), gauge, raw*scale+offset."""

    column: str
    channels: tuple
    unit: str = None
    gauge: bool = False
    scale: float = 1.0
    offset: float = 0.0
    missing: float = None
    optional: bool = False


@dataclass(frozen=True)
class ChannelMap:
    """Parsed map: column specs in file order, constants (schema units), built-in match rule."""

    source: str
    columns: dict
    constants: dict = field(default_factory=dict)
    kinds: tuple = ()
    match: tuple = ()


def unit_name(spelling, where, error=ChannelMapError):
    """Unit-table name of ``spelling``; ``error`` naming ``where`` if unknown."""
    try:
        return units.canonical(spelling)
    except units.UnitError as exc:
        raise error(f"{where}: {exc}") from None


def in_unit(values, source, target, where, error=ChannelMapError):
    """``values`` from unit ``source`` to ``target``; ``error`` naming ``where`` if incompatible."""
    try:
        return units.convert(values, source, target)
    except units.UnitError as exc:
        raise error(f"{where}: {exc}") from None


def _number(value, where):
    """``value`` as float; ChannelMapError naming ``where`` otherwise."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ChannelMapError(f"{where}: {value!r} is not a number")
    return float(value)


def _finite(value, where, nonzero=False):
    """``value`` as finite float (non-zero if asked); ChannelMapError otherwise."""
    number = _number(value, where)
    if not math.isfinite(number) or (nonzero and number == 0.0) or abs(number) > MAX_FACTOR:
        raise ChannelMapError(f"{where}: {value!r}: must be a finite number{', not 0,' if nonzero else ''} "
                              f"within ±{MAX_FACTOR:g}")
    return number


def _names(value, where):
    """Channel entry (name or list) as a tuple."""
    names = (value,) if isinstance(value, str) else tuple(value) if isinstance(value, list) else ()
    if not names or not all(isinstance(n, str) and n for n in names):
        raise ChannelMapError(f"{where}: expected a channel name or a list of channel names, got {value!r}")
    return names


def _column(source, column, entry):
    """One ``[columns]`` entry as a ColumnSpec."""
    where = f"{source}: columns.{column}"
    if not isinstance(entry, dict):
        return ColumnSpec(column, _names(entry, where))
    unknown = sorted(set(entry) - COLUMN_KEYS)
    if unknown:
        raise ChannelMapError(f"{where}: unknown key {unknown[0]!r} (known: {', '.join(sorted(COLUMN_KEYS))})")
    if "channel" not in entry:
        raise ChannelMapError(f"{where}: missing key 'channel'")
    unit = entry.get("unit")
    if unit is not None:
        if not isinstance(unit, str):
            raise ChannelMapError(f"{where}.unit: {unit!r} is not a unit name")
        unit = unit_name(unit, f"{where}.unit")
    for flag in ("gauge", "optional"):
        if not isinstance(entry.get(flag, False), bool):
            raise ChannelMapError(f"{where}.{flag}: expected true or false, got {entry[flag]!r}")
    spec = ColumnSpec(column, _names(entry["channel"], f"{where}.channel"), unit, entry.get("gauge", False),
                      _finite(entry.get("scale", 1.0), f"{where}.scale", nonzero=True),
                      _finite(entry.get("offset", 0.0), f"{where}.offset"),
                      None if "missing" not in entry else _number(entry["missing"], f"{where}.missing"),
                      entry.get("optional", False))
    if spec.gauge and SCHEMA_UNITS.get(column) != "kPa":
        raise ChannelMapError(f"{where}.gauge: only pressure columns (kPa) can be gauge, not {column!r}")
    if spec.gauge and column == "p_amb":
        raise ChannelMapError(f"{where}.gauge: p_amb is the ambient pressure itself, it cannot be gauge")
    return spec


def _constant(source, column, entry):
    """One ``[constants]`` entry in the column's schema unit."""
    where = f"{source}: constants.{column}"
    if not isinstance(entry, dict):
        return _number(entry, where)
    unknown = sorted(set(entry) - CONSTANT_KEYS)
    if unknown:
        raise ChannelMapError(f"{where}: unknown key {unknown[0]!r} (known: value, unit)")
    if "value" not in entry:
        raise ChannelMapError(f"{where}: missing key 'value'")
    value = _number(entry["value"], f"{where}.value")
    if "unit" not in entry:
        return value
    if column not in SCHEMA_UNITS:
        raise ChannelMapError(f"{where}.unit: {column!r} is not a schema column, it has no unit to convert to")
    return float(in_unit(value, unit_name(str(entry["unit"]), f"{where}.unit"), SCHEMA_UNITS[column], f"{where}.unit"))


def parse(document, source):
    """ChannelMap of TOML ``document`` from ``source`` (path or built-in name)."""
    unknown = sorted(set(document) - TABLES)
    if unknown:
        raise ChannelMapError(f"{source}: unknown table [{unknown[0]}] (known: [columns], [constants])")
    columns, constants = document.get("columns", {}), document.get("constants", {})
    if not isinstance(columns, dict) or not isinstance(constants, dict):
        raise ChannelMapError(f"{source}: [columns] and [constants] must be tables")
    if not columns and not constants:
        raise ChannelMapError(f"{source}: no [columns] and no [constants]: the map maps nothing")
    both = sorted(set(columns) & set(constants))
    if both:
        raise ChannelMapError(f"{source}: column {both[0]!r} is both in [columns] and in [constants]")
    if "t" in constants:
        raise ChannelMapError(f"{source}: constants.t: time cannot be a constant")
    for name in (*columns, *constants):
        if not COLUMN_NAME.match(name):
            raise ChannelMapError(f"{source}: column {name!r}: a column name holds no comma, quote, line break "
                                  f"or surrounding blank (it heads a CSV column)")
    match = document.get("match", {})
    return ChannelMap(
        str(source),
        {name: _column(source, name, entry) for name, entry in columns.items()},
        {name: _constant(source, name, entry) for name, entry in constants.items()},
        tuple(match.get("kinds", ())),
        tuple(_names(entry, f"{source}: match.channels") for entry in match.get("channels", ())),
    )


def load(path):
    """ChannelMap of the TOML at ``path``; ChannelMapError naming file and key."""
    return parse(read_toml(path, ChannelMapError, "channel map"), path)


def builtin_maps():
    """The built-in maps, file-name order."""
    folder = resources.files("ecuboost") / "data" / "maps"
    maps = []
    for entry in sorted(folder.iterdir(), key=lambda e: e.name):
        if entry.name.endswith(".toml"):
            with resources.as_file(entry) as path:
                maps.append(parse(read_toml(path, ChannelMapError, "channel map"), f"built-in map {Path(entry.name).stem}"))
    return maps


def identity(names, source):
    """Map taking each of ``names`` from the channel of that name, schema columns first."""
    ordered = [n for n in SCHEMA_UNITS if n in names] + [n for n in names if n not in SCHEMA_UNITS]
    return ChannelMap(source, {name: ColumnSpec(name, (name,)) for name in ordered})
