"""A bus configuration checked before anything runs: frames the interface can carry, signals that hold their range.

The bench and the peers send classic CAN frames (11-bit IDs, at most 8 bytes): a mapped message
with an extended ID, more bytes or CAN FD is refused here, not after the run. Every signal of a
mapped message needs a finite non-zero scale (raw = (value - offset) / scale), and every mapped
signal's bits must hold the range its DBC gives it (else the value is pinned at the largest raw
value). XCP identifiers must be free in the DBC, or the ECU would take those frames as commands.
"""

import math
from types import SimpleNamespace

from ecuboost.can.codec import limits
from ecuboost.errors import BusError

CLASSIC_CAN_BYTES = 8
STANDARD_ID_MAX = 0x7FF


def check_message(message, dbc_path) -> None:
    """Raise BusError naming ``message`` (cantools) if a classic-CAN interface cannot carry it."""
    where = f"{dbc_path}: message {message.name} (0x{message.frame_id:X})"
    if message.is_extended_frame:
        raise BusError(f"{where}: extended (29-bit) ID; the bench sends classic 11-bit frames")
    if getattr(message, "is_fd", False) or message.length > CLASSIC_CAN_BYTES:
        raise BusError(f"{where}: {message.length} bytes (CAN FD); the bench carries classic CAN, "
                       f"at most {CLASSIC_CAN_BYTES} bytes")
    for signal in message.signals:
        scale = signal.conversion.scale
        if not math.isfinite(scale) or scale == 0:
            raise BusError(f"{where}: signal {signal.name}: scale {scale:g}; a value cannot be encoded")


def carried_range(signal) -> tuple:
    """Return (low, high), the physical values the bits of cantools ``signal`` can hold (its unit), whatever its range."""
    unbounded = SimpleNamespace(minimum=None, maximum=None, conversion=signal.conversion, length=signal.length,
                                is_signed=signal.is_signed)
    return limits(unbounded)  # the codec's own limits of the raw range, no DBC range to clip them


def _shown(value) -> str:
    """Return a range end for messages ('-' where the DBC gives none)."""
    return "-" if value is None else f"{value:g}"


def check_range(message, signal, dbc_path) -> None:
    """Raise BusError if the DBC range of mapped ``signal`` lies beyond what its bits and scale can hold."""
    if signal.minimum == signal.maximum == 0:
        return  # [0|0]: the DBC gives no range
    low, high = carried_range(signal)
    slack = abs(signal.conversion.scale) * 0.5
    if any(v is not None and (v < low - slack or v > high + slack) for v in (signal.minimum, signal.maximum)):
        unit = f" {signal.unit}" if signal.unit else ""
        raise BusError(f"{dbc_path}: message {message.name} signal {signal.name}: {signal.length} bits at scale "
                       f"{signal.conversion.scale:g} hold {low:g} ... {high:g}{unit}, but its range is "
                       f"[{_shown(signal.minimum)}, {_shown(signal.maximum)}]; values beyond would be pinned")


def check_free_ids(db, ids, dbc_path, what="XCP") -> None:
    """Raise BusError if CAN IDs ``ids`` (master, slave) collide with each other or with a message of ``db``."""
    if ids is None:
        return
    if len(set(ids)) != len(ids):
        raise BusError(f"{what} master and slave IDs are both 0x{ids[0]:X}; they must differ")
    taken = {m.frame_id: m.name for m in db.messages if not m.is_extended_frame}
    for frame_id in ids:
        if not 0 <= frame_id <= STANDARD_ID_MAX:
            raise BusError(f"{what} ID 0x{frame_id:X} is no 11-bit CAN ID (0 ... 0x7FF)")
        if frame_id in taken:
            raise BusError(f"{what} ID 0x{frame_id:X} is message {taken[frame_id]} of {dbc_path}; choose a free ID "
                           f"(--xcp-master-id, --xcp-slave-id)")
