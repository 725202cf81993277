"""Signal maps (TOML): which DBC ``Message.Signal`` carries each quantity, its unit, send cycle, E2E.

Format: docs/your-ecu.md.
"""

import math
from dataclasses import dataclass
from pathlib import Path

from ecuboost.can.busconfig import check_message, check_range
from ecuboost.can.codec import Codec
from ecuboost.can.database import default_dbc_path, e2e_data_ids_attribute, load_database, native_map_path
from ecuboost.errors import BusError
from ecuboost.tomlfile import read_toml
from ecuboost.units import UnitError, conversion

E2E_PROFILES = ("P02",)


@dataclass(frozen=True)
class Binding:
    """``quantity`` in ``message``.``signal``: quantity = signal · scale + offset."""

    quantity: str
    message: str
    signal: str
    unit: str
    scale: float
    offset: float
    mux: tuple  # (multiplexer signal, multiplexer id) or ()

    def to_quantity(self, value) -> float:
        """Signal value (DBC unit) as the quantity (its unit)."""
        return value * self.scale + self.offset

    def to_signal(self, value) -> float:
        """Quantity (its unit) as the signal value (DBC unit)."""
        return (value - self.offset) / self.scale


def _fail(source, key, text):
    """Raise BusError naming map file and key."""
    raise BusError(f"{source}: {key}: {text}")


def _signal_of(db, text, source, key):
    """(message, signal) of "Message.Signal" ``text``; BusError if absent."""
    if not isinstance(text, str) or text.count(".") != 1:
        _fail(source, key, f"must be \"Message.Signal\", got {text!r}")
    message_name, signal_name = text.split(".")
    try:
        message = db.get_message_by_name(message_name)
    except KeyError:
        _fail(source, key, f"message {message_name!r} is not in the DBC")
    names = [s.name for s in message.signals]
    if signal_name not in names:
        _fail(source, key, f"signal {signal_name!r} is not in DBC message {message_name} (has {', '.join(names)})")
    return message, message.get_signal_by_name(signal_name)


def _mux_of(message, signal, source, key) -> tuple:
    """(multiplexer signal, id) of ``signal``, () if not multiplexed."""
    if signal.multiplexer_ids is None:
        return ()
    if len(signal.multiplexer_ids) != 1:
        _fail(source, key, f"signal {signal.name} is in several multiplexer groups {signal.multiplexer_ids}")
    return (signal.multiplexer_signal, signal.multiplexer_ids[0])


def _binding(db, quantity, entry, unit, source) -> Binding:
    """Binding of one [signals] entry; ``unit``: the quantity's unit ("" = none)."""
    key = f"signals.{quantity}"
    explicit = None
    if isinstance(entry, dict):
        unknown = set(entry) - {"signal", "unit"}
        if unknown or "signal" not in entry:
            _fail(source, key, "needs signal = \"Message.Signal\" and optionally unit = \"...\"")
        entry, explicit = entry["signal"], entry.get("unit")
        if not isinstance(explicit, (str, type(None))):
            _fail(source, key + ".unit", f"must be a string, got {explicit!r}")
    message, signal = _signal_of(db, entry, source, key)
    signal_unit = explicit if explicit is not None else (signal.unit or "")
    scale, offset = 1.0, 0.0
    if unit and signal_unit and signal_unit != unit:
        try:
            scale, offset = conversion(signal_unit, unit)
        except UnitError as exc:
            _fail(source, key, f"{message.name}.{signal.name}: {exc}")
    return Binding(quantity, message.name, signal.name, signal_unit or unit, scale, offset,
                   _mux_of(message, signal, source, key))


def _e2e_spec(db, name, entry, source) -> tuple:
    """(message, data IDs) of one [e2e] entry; IDs from the map or the DBC."""
    key = f"e2e.{name}"
    try:
        message = db.get_message_by_name(name)
    except KeyError:
        _fail(source, key, f"message {name!r} is not in the DBC")
    table = entry if isinstance(entry, dict) else {"profile": entry}
    if set(table) - {"profile", "data_ids"} or table.get("profile") not in E2E_PROFILES:
        _fail(source, key, f"must be a profile ({', '.join(E2E_PROFILES)}) or {{profile, data_ids}}, got {entry!r}")
    ids = table.get("data_ids", e2e_data_ids_attribute(message))
    if (not isinstance(ids, list) or len(ids) != 16
            or not all(isinstance(i, int) and not isinstance(i, bool) and 0 <= i <= 255 for i in ids)):
        _fail(source, key, "profile 2 needs 16 data IDs in 0..255 (data_ids, or the DBC's E2EDataIDList)")
    return name, tuple(ids)


def _cycles(db, table, source) -> dict:
    """Message -> cycle time (s) from [cycle_ms]."""
    cycles = {}
    for name, value in table.items():
        try:
            db.get_message_by_name(name)
        except KeyError:
            _fail(source, f"cycle_ms.{name}", f"message {name!r} is not in the DBC")
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 < value < 65536:
            _fail(source, f"cycle_ms.{name}", f"must be a cycle time in ms (0 < ms < 65536), got {value!r}")
        cycles[name] = value / 1000.0
    return cycles


def _default(signal) -> float:
    """Value of an unnamed signal: DBC initial, else in-range value nearest 0."""
    if signal.initial is not None:
        return signal.initial
    low = -math.inf if signal.minimum is None else signal.minimum
    high = math.inf if signal.maximum is None else signal.maximum
    return min(max(0.0, low), high)


class SignalMap:
    """A DBC with a map: bindings by quantity, codec (E2E as mapped), cycle times."""

    def __init__(self, dbc_path, bindings, cycles, e2e, source):
        self.dbc_path = str(dbc_path)
        self.source = str(source)
        self.db = load_database(dbc_path, e2e=tuple(sorted(e2e.items())))
        self.bindings = dict(bindings)
        for binding in self.bindings.values():  # before the codec: it divides by each scale
            message = self.db.get_message_by_name(binding.message)
            check_message(message, self.dbc_path)
            check_range(message, message.get_signal_by_name(binding.signal), self.dbc_path)
        self.codec = Codec(self.db)
        self._cycles = dict(cycles)
        self._by_message = {}
        for binding in self.bindings.values():
            self._by_message.setdefault(binding.message, []).append(binding)
        self.frame_ids = frozenset(self.codec[name].frame_id for name in self._by_message)
        for name in self._by_message:
            self.cycle_time_s(name)  # every mapped message has a send cycle, or the map is refused now

    def __contains__(self, quantity) -> bool:
        """Whether the map names ``quantity``."""
        return quantity in self.bindings

    @property
    def messages(self) -> tuple:
        """Messages carrying a mapped quantity, map order."""
        return tuple(self._by_message)

    def messages_of(self, quantities) -> tuple:
        """Messages carrying any of ``quantities``, map order."""
        wanted = set(quantities)
        return tuple(name for name, bound in self._by_message.items() if any(b.quantity in wanted for b in bound))

    def quantities_in(self, message) -> tuple:
        """Quantities ``message`` carries."""
        return tuple(b.quantity for b in self._by_message.get(message, ()))

    def cycle_time_s(self, message) -> float:
        """Send cycle (s): the map's [cycle_ms], else DBC GenMsgCycleTime."""
        if message in self._cycles:
            return self._cycles[message]
        cycle = self.db.get_message_by_name(message).cycle_time
        if not cycle:
            raise BusError(f"{self.source}: message {message} has no GenMsgCycleTime in {self.dbc_path}; "
                           f"give it in [cycle_ms]")
        return cycle / 1000.0

    def encode_groups(self, message, quantities) -> list:
        """Signal dicts for ``message`` carrying ``quantities``, one per multiplexer group."""
        cantools_message = self.db.get_message_by_name(message)
        groups = {}
        for binding in self._by_message[message]:
            if binding.quantity in quantities:
                groups.setdefault(binding.mux, {})[binding.signal] = binding.to_signal(quantities[binding.quantity])
        out = []
        for mux, values in groups.items():
            selected = {mux[0]: mux[1]} if mux else {}
            for signal in cantools_message.signals:
                if signal.name in values or signal.name in selected:
                    continue
                if signal.multiplexer_ids is None or (mux and mux[1] in signal.multiplexer_ids
                                                      and signal.multiplexer_signal == mux[0]):
                    selected[signal.name] = _default(signal)
            out.append(self.codec[message].saturate({**selected, **values}))
        return out

    def decode(self, message, values) -> dict:
        """Quantity -> value (its unit) of the mapped signals in ``values``."""
        return {b.quantity: b.to_quantity(values[b.signal]) for b in self._by_message.get(message, ())
                if b.signal in values}


def load_signal_map(path, dbc_path, units, required=()) -> SignalMap:
    """Map ``path`` over DBC ``dbc_path``; ``units``: quantity -> unit; BusError naming the fault."""
    path = Path(path)
    data = read_toml(path, BusError, "signal map")
    unknown = set(data) - {"signals", "cycle_ms", "e2e"}
    if unknown:
        _fail(path, sorted(unknown)[0], "unknown table (allowed: signals, cycle_ms, e2e)")
    signals, cycles, e2e = (data.get(k, {}) for k in ("signals", "cycle_ms", "e2e"))
    for name, table in (("signals", signals), ("cycle_ms", cycles), ("e2e", e2e)):
        if not isinstance(table, dict):
            _fail(path, name, "must be a table")
    db = load_database(dbc_path)
    for quantity in signals:
        if quantity not in units:
            _fail(path, f"signals.{quantity}", f"unknown quantity (known: {', '.join(units)})")
    for quantity in required:
        if quantity not in signals:
            _fail(path, f"signals.{quantity}", "missing: the bench needs " + ", ".join(required))
    bindings = {q: _binding(db, q, entry, units[q], path) for q, entry in signals.items()}
    return SignalMap(dbc_path, bindings, _cycles(db, cycles, path),
                     dict(_e2e_spec(db, name, entry, path) for name, entry in e2e.items()), path)


def open_signal_map(dbc=None, signals=None, units=None, required=()) -> SignalMap:
    """SignalMap of ``dbc`` and ``signals`` (None: shipped); ``units`` a dict or a function of the quantities."""
    if (dbc is None) != (signals is None):
        raise BusError("--dbc and --signals go together: a foreign DBC needs its signal map, and a map its DBC")
    dbc, signals = (str(default_dbc_path()), str(native_map_path())) if dbc is None else (dbc, signals)
    if callable(units):
        table = read_toml(signals, BusError, "signal map").get("signals", {})
        units = units(list(table) if isinstance(table, dict) else [])
    return load_signal_map(signals, dbc, units, required)
