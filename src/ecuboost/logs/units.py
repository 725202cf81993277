"""The one unit table of ecuboost: every unit a log may use, and its conversion to the schema units.

Each unit belongs to a quantity and is an affine map onto that quantity's base unit,
``base = value * factor + offset``. The base units are the schema's (kPa, K, rad/s, %,
kg/s, s), except engine speed, whose schema unit rpm is converted like any other speed.
Spellings found in logs (``Bar``, ``*C``, ``°F``, ``1/min``, ``msec``, …) are aliases.
"""

import math
from dataclasses import dataclass

import numpy as np

from ecuboost.errors import DataFormatError


@dataclass(frozen=True)
class Unit:
    """One unit: its quantity and the affine map value * factor + offset onto the quantity's base unit."""

    name: str
    quantity: str
    factor: float
    offset: float = 0.0


PSI_KPA = 6.894757293168361
"""kPa per psi (lbf/in², 0.45359237 kg × 9.80665 m/s² / 0.0254² m²)."""
LB_KG = 0.45359237
"""kg per avoirdupois pound."""

UNITS = {u.name: u for u in (
    Unit("kPa", "pressure", 1.0),
    Unit("Pa", "pressure", 1e-3),
    Unit("hPa", "pressure", 0.1),
    Unit("mbar", "pressure", 0.1),
    Unit("bar", "pressure", 100.0),
    Unit("psi", "pressure", PSI_KPA),
    Unit("K", "temperature", 1.0),
    Unit("degC", "temperature", 1.0, 273.15),
    Unit("degF", "temperature", 5.0 / 9.0, 273.15 - 32.0 * 5.0 / 9.0),
    Unit("rad/s", "rotational speed", 1.0),
    Unit("rpm", "rotational speed", 2.0 * math.pi / 60.0),
    Unit("%", "ratio", 1.0),
    Unit("kg/s", "mass flow", 1.0),
    Unit("g/s", "mass flow", 1e-3),
    Unit("kg/h", "mass flow", 1.0 / 3600.0),
    Unit("lb/min", "mass flow", LB_KG / 60.0),
    Unit("s", "time", 1.0),
    Unit("ms", "time", 1e-3),
)}
"""Every known unit by its canonical name."""

ALIASES = {
    "kpa": "kPa", "pa": "Pa", "hpa": "hPa", "mbar": "mbar", "bar": "bar", "psi": "psi", "psig": "psi",
    "k": "K", "kelvin": "K",
    "degc": "degC", "°c": "degC", "*c": "degC", "c": "degC", "deg c": "degC", "celsius": "degC", "ºc": "degC",
    "degf": "degF", "°f": "degF", "*f": "degF", "f": "degF", "deg f": "degF", "fahrenheit": "degF", "ºf": "degF",
    "rad/s": "rad/s", "rad/sec": "rad/s",
    "rpm": "rpm", "1/min": "rpm", "min-1": "rpm", "u/min": "rpm", "r/min": "rpm",
    "%": "%", "pct": "%", "percent": "%",
    "kg/s": "kg/s", "g/s": "g/s", "g/sec": "g/s", "gps": "g/s", "kg/h": "kg/h", "kg/hr": "kg/h",
    "lb/min": "lb/min", "lbs/min": "lb/min", "lbm/min": "lb/min",
    "s": "s", "sec": "s", "secs": "s", "second": "s", "seconds": "s",
    "ms": "ms", "msec": "ms", "millisecond": "ms", "milliseconds": "ms",
}
"""Spellings seen in logs (lower case) -> canonical unit name."""


def lookup(spelling):
    """Return the Unit for ``spelling`` (any alias, any case), or None if it is not a known unit."""
    name = ALIASES.get(spelling.strip().lower())
    return UNITS[name] if name else None


def convert(values, source, target, where, error=DataFormatError):
    """Return ``values`` (float64) converted from unit ``source`` to ``target``; raise ``error`` naming ``where`` across quantities."""
    a, b = UNITS[source], UNITS[target]
    if a.quantity != b.quantity:
        raise error(f"{where}: unit {source} is a {a.quantity}, the column needs a {b.quantity} ({target})")
    values = np.asarray(values, dtype=np.float64)
    if a == b:
        return values
    return (values * a.factor + (a.offset - b.offset)) / b.factor


def resolve(spelling, where, error=DataFormatError):
    """Return the canonical name of unit ``spelling``; raise ``error`` naming ``where`` and the known units."""
    unit = lookup(spelling)
    if unit is None:
        raise error(f"{where}: unknown unit {spelling!r} (known: {', '.join(UNITS)})")
    return unit.name
