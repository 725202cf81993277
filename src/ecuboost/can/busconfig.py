"""Bus configuration checks before a run: classic CAN frames, signals that hold their range, free XCP IDs."""

import math
from types import SimpleNamespace

from ecuboost.can.codec import limits
from ecuboost.errors import BusError

CLASSIC_CAN_BYTES = 8
STANDARD_ID_MAX = 0x7FF


def check_message(message, dbc_path) -> None:
    """BusError naming ``message`` if classic CAN (11-bit, <= 8 bytes) cannot carry it."""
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
    """(low, high) physical values the bits of ``signal`` hold (its unit)."""
    unbounded = SimpleNamespace(minimum=None, maximum=None, conversion=signal.conversion, length=signal.length,
                                is_signed=signal.is_signed)
    return limits(unbounded)  # the codec's own limits of the raw range, no DBC range to clip them


def _shown(value) -> str:
    """A range end for messages, '-' where none."""
    return "-" if value is None else f"{value:g}"


def check_range(message, signal, dbc_path) -> None:
    """BusError if the DBC range of ``signal`` exceeds what its bits and scale hold."""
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
    """BusError if IDs ``ids`` (master, slave) collide with each other or ``db``."""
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
