"""DBC message encode/decode: cantools, or a layout compiled once per message (fast path).

Fast path: little-endian integer signals, no multiplexing; tests check it bit-exact against cantools.
"""

import math

import can
from cantools.autosar import apply_profile2_crc, check_profile2_crc
from crccheck.crc import Crc8Autosar

from ecuboost.can.compiled import OutOfRange, compile_decoder, compile_packer
from ecuboost.can.database import e2e_signals, is_e2e_protected
from ecuboost.errors import BusError, shown


CRC8_TABLE = tuple(Crc8Autosar.calc(bytes([b]), initvalue=0) ^ 0xFF for b in range(256))
"""CRC-8H2F (the CRC of E2E profile 2) of each byte from a zero register, built with crccheck."""


def profile2_crc(payload: bytes, data_ids) -> int:
    """E2E profile 2 CRC of ``payload``: CRC-8H2F over bytes 1..n-1 and DataIDList[counter]."""
    crc = 0xFF
    for byte in payload[1:]:
        crc = CRC8_TABLE[crc ^ byte]
    return CRC8_TABLE[crc ^ data_ids[payload[1] & 0xF]] ^ 0xFF


def limits(signal) -> tuple:
    """(low, high) physical values a cantools signal carries: DBC range within raw range."""
    low = -math.inf if signal.minimum is None else signal.minimum
    high = math.inf if signal.maximum is None else signal.maximum
    if signal.conversion.is_float:
        return low, high
    raw = (-(1 << (signal.length - 1)), (1 << (signal.length - 1)) - 1) if signal.is_signed else (0, (1 << signal.length) - 1)
    ends = sorted(r * signal.conversion.scale + signal.conversion.offset for r in raw)
    return max(low, ends[0]), min(high, ends[1])


def _layout(signal) -> tuple:
    """(name, shift, mask, sign bit, conversion, low, high) of a signal."""
    tolerance = abs(signal.conversion.scale) * 1e-6
    low, high = limits(signal)
    return (signal.name, signal.start, (1 << signal.length) - 1,
            1 << (signal.length - 1) if signal.is_signed else 0,
            signal.conversion, low - tolerance, high + tolerance)


def _fast_path_possible(message) -> bool:
    """Whether every signal of ``message`` fits the little-endian integer layout."""
    return not message.is_multiplexed() and all(
        s.byte_order == "little_endian" and not s.conversion.is_float for s in message.signals
    )


class MessageCodec:
    """Encode/decode one DBC message's payload (physical values in DBC units)."""

    def __init__(self, message, fast=True):
        self.message = message
        self.name = message.name
        self.frame_id = message.frame_id
        self.length = message.length
        self.e2e = is_e2e_protected(message)
        self.multiplexed = message.is_multiplexed()
        self.signal_names = tuple(s.name for s in message.signals)
        self.fast = fast and _fast_path_possible(message)
        self._layout = tuple(_layout(s) for s in message.signals)
        self.ranges = {s.name: limits(s) for s in message.signals}
        if self.fast:
            self._pack = compile_packer([(n, shift, mask, conversion, low, high)
                                         for n, shift, mask, _, conversion, low, high in self._layout],
                                        self.length, by_name=True)
            self._decode = compile_decoder([(n, shift, mask, sign, conversion.scale, conversion.offset)
                                            for n, shift, mask, sign, conversion, _, _ in self._layout])
        self.multiplexed = message.is_multiplexed()
        self._data_ids = tuple(message.autosar.e2e.data_ids) if self.e2e else ()
        self._e2e_names = e2e_signals(message) if self.e2e else ()

    def saturate(self, values: dict) -> dict:
        """``values`` clipped into each signal's carried range, as a sensor saturates."""
        out = dict(values)
        for name, (low, high) in self.ranges.items():
            if name in out:
                out[name] = min(max(out[name], low), high)
        return out

    def out_of_range(self, values: dict):
        """First signal missing or outside its DBC range, else None; multiplexed: present ones only."""
        for name, *_, low, high in self._layout:
            if self.multiplexed and name not in values:
                continue
            value = values.get(name)
            if value is None and self.multiplexed:
                continue  # a multiplexed frame carries only the signals of its multiplexer value
            if not (isinstance(value, (int, float)) and low <= value <= high):
                return name
        return None

    def _reject(self, values):
        """Raise BusError naming the first missing or out-of-range signal."""
        name = self.out_of_range(values)
        if name is not None and name not in values:
            raise BusError(f"{self.name}: signal {name!r} missing (need {list(self.signal_names)})")
        if name is not None:
            raise BusError(f"{self.name}: signal {name} = {shown(values[name])} outside {list(self.ranges[name])}")

    def encode(self, values: dict) -> bytes:
        """Payload of ``values`` (signal -> DBC units); E2E fields as given."""
        if not self.fast:
            self._reject(values)
            return bytes(self.message.encode(values, strict=True))
        try:
            return self._pack(values)
        except (KeyError, TypeError, OutOfRange):
            pass
        self._reject(values)
        raise BusError(f"{self.name}: cannot encode {values!r}")

    def decode(self, data: bytes) -> dict:
        """Signal -> physical value of payload ``data``; no choice names."""
        if len(data) != self.length:
            raise BusError(f"{self.name}: payload has {len(data)} bytes, DBC says {self.length}")
        if not self.fast:
            return self.message.decode(bytes(data), decode_choices=False)
        return self._decode(data)

    def encode_protected(self, values: dict, counter: int) -> bytes:
        """Payload with E2E profile 2 Counter (0..15) and CRC filled in."""
        crc, count = self._e2e_names
        payload = self.encode({**values, crc: 0, count: counter & 0xF})
        if not self.fast:
            return bytes(apply_profile2_crc(payload, self.message))
        return bytes([profile2_crc(payload, self._data_ids)]) + payload[1:]

    def crc_ok(self, data: bytes) -> bool:
        """Whether the E2E profile 2 CRC of ``data`` is correct."""
        if not self.fast:
            return bool(check_profile2_crc(bytes(data), self.message))
        return data[0] == profile2_crc(data, self._data_ids)


class PayloadPacker:
    """Payloads of one message from chosen signals (DBC units), saturated; bit-exact with ``encode``."""

    def __init__(self, codec: MessageCodec, names, fixed: dict):
        """Pack ``names`` in order; ``fixed``: the other signals' values (DBC units)."""
        self.codec = codec
        self.names = tuple(names)
        self.fixed = dict(fixed)
        if codec.e2e:
            self.fixed.update(dict.fromkeys(codec._e2e_names, 0))
        if not codec.fast:
            return
        fields = {n: (n, shift, mask, conversion, *codec.ranges[n]) for n, shift, mask, _, conversion, _, _ in
                  codec._layout}
        fixed_names = tuple(self.fixed)
        base = compile_packer([fields[n] for n in fixed_names], codec.length, clip=True)(
            *codec.saturate(self.fixed).values())
        taken = self.names + ((codec._e2e_names[1],) if codec.e2e else ())
        self._pack = compile_packer([fields[n] for n in taken], codec.length, int.from_bytes(base, "little"),
                                    clip=True)

    def _general(self, values, counter) -> bytes:
        """Payload of ``values`` through saturate and encode, which refuse bad values."""
        codec = self.codec
        signals = codec.saturate({**self.fixed, **dict(zip(self.names, values))})
        return codec.encode_protected(signals, counter) if codec.e2e else codec.encode(signals)

    def pack(self, values, counter=0) -> bytes:
        """Payload of ``values`` (DBC units, ``names`` order); E2E counter 0..15."""
        codec = self.codec
        if not codec.fast:
            return self._general(values, counter)
        try:
            if not codec.e2e:
                return self._pack(*values)
            payload = self._pack(*values, counter & 0xF)
        except (OutOfRange, TypeError):
            return self._general(values, counter)
        return bytes((profile2_crc(payload, codec._data_ids),)) + payload[1:]


class Codec:
    """All message codecs of a cantools database, by name and frame ID."""

    def __init__(self, db, fast=True):
        self.db = db
        self.by_name = {m.name: MessageCodec(m, fast) for m in db.messages}
        self.by_id = {c.frame_id: c for c in self.by_name.values()}

    def __getitem__(self, name) -> MessageCodec:
        """Codec of message ``name``; BusError if absent."""
        try:
            return self.by_name[name]
        except KeyError:
            raise BusError(f"message {name!r} is not in the DBC (have {sorted(self.by_name)})") from None

    def frame(self, name, payload: bytes, timestamp=0.0) -> can.Message:
        """python-can Message of ``name`` carrying ``payload`` at ``timestamp`` (s)."""
        codec = self[name]
        return can.Message(arbitration_id=codec.frame_id, is_extended_id=False, data=payload,
                           timestamp=timestamp)
