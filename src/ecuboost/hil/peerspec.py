"""What one stand-alone peer process runs, as a value the bench hands to the child process in JSON."""

import json
import math
import types
from dataclasses import MISSING, asdict, dataclass, fields, is_dataclass

from ecuboost.errors import BusError
from ecuboost.plant.conditions import Conditions


@dataclass(frozen=True)
class BusEnd:
    """A peer's bus, log and stats files, run time (s, None: until a signal), DBC and signal map."""

    interface: str
    channel: str
    log_path: str | None = None
    stats_path: str | None = None
    duration_s: float | None = None
    dbc_path: str | None = None
    signals_path: str | None = None


@dataclass(frozen=True)
class PlantSpec:
    """The plant peer: conditions, N (rpm), throttle and duty (%) until the bus sets them, files, pulsation (kPa)."""

    bus: BusEnd
    conditions: Conditions = Conditions()
    N_rpm: float = 2500.0
    throttle_pct: float = 100.0
    duty_pct: float = 0.0
    model_path: str | None = None
    scenario_path: str | None = None
    pulsation_kPa: float | None = None


@dataclass(frozen=True)
class EcuSpec:
    """The ECU peer: calibration, XCP (master, slave) IDs and final calibration, learned table file."""

    bus: BusEnd
    cal_path: str | None = None
    xcp_ids: tuple[int, int] | None = None
    xcp_cal_out: str | None = None
    learned_path: str | None = None


SPECS = {"plant": PlantSpec, "ecu": EcuSpec}
"""Peer name -> its spec class."""


def to_json(spec) -> str:
    """Return ``spec`` as one line of JSON."""
    return json.dumps(asdict(spec), allow_nan=False)


def from_json(name, text):
    """Return the spec of peer ``name`` from JSON ``text``; BusError naming the bad key."""
    if name not in SPECS:
        raise BusError(f"peer {name!r}: expected one of {', '.join(SPECS)}")
    try:
        document = json.loads(text)
    except ValueError as exc:
        raise BusError(f"{name} spec: not JSON: {exc}") from None
    return _build(SPECS[name], document, f"{name} spec")


def _build(cls, document, where):
    """Return dataclass ``cls`` from JSON object ``document``, each value checked."""
    if not isinstance(document, dict):
        raise BusError(f"{where}: expected a JSON object")
    known = {f.name: f for f in fields(cls)}
    unknown = sorted(set(document) - set(known))
    if unknown:
        raise BusError(f"{where}: unknown key {unknown[0]!r}; expected {', '.join(known)}")
    values = {}
    for name, field in known.items():
        if name in document:
            values[name] = _value(field.type, document[name], f"{where}.{name}")
        elif field.default is MISSING:
            raise BusError(f"{where}: missing key {name!r}")
    return cls(**values)


def _value(kind, value, where):
    """Return ``value`` checked against type ``kind``."""
    if isinstance(kind, types.UnionType):
        inner = next(k for k in kind.__args__ if k is not type(None))
        return None if value is None else _value(inner, value, where)
    if is_dataclass(kind):
        return _build(kind, value, where)
    if getattr(kind, "__origin__", None) is tuple:
        if not (isinstance(value, list) and len(value) == len(kind.__args__)):
            raise BusError(f"{where}: expected a list of {len(kind.__args__)}, got {value!r}")
        return tuple(_value(k, v, where) for k, v in zip(kind.__args__, value))
    number = isinstance(value, (int, float)) and not isinstance(value, bool)
    if kind is float and number and math.isfinite(value):
        return float(value)
    if (kind is int and number and isinstance(value, int)) or (kind is str and isinstance(value, str)):
        return value
    raise BusError(f"{where}: expected {'a finite number' if kind is float else kind.__name__}, got {value!r}")
