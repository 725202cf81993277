"""A bus log (python-can ``.asc`` / ``.blf`` / ``.mf4``) decoded through a signal map into measured-data columns.

One row per frame carrying the row quantity (default ``p_ic``: the ECU's sampling of the plant);
every other mapped quantity is the value of its newest frame at that moment (NaN before the first).
Time t (s) counts from ``t0`` (a log timestamp, default the first frame). Frames that fail the DBC
checks are skipped and counted, never decoded into the table; frames the map does not name are
ignored (counted as ``ignored``).
"""

import math

import can

from ecuboost.can.validation import FrameValidator
from ecuboost.errors import DataFormatError


def read_log(path):
    """Return the frames of a python-can log file; raise DataFormatError naming the file if unreadable."""
    try:
        return list(can.LogReader(str(path)))
    except (OSError, ValueError, can.CanError) as exc:
        raise DataFormatError(f"{path}: cannot read CAN log: {exc}") from exc


def decode_log(frames, signal_map, t0=None, row_quantity="p_ic"):
    """Return (columns dict of lists, rejected and ignored counts) for log ``frames`` decoded with ``signal_map``."""
    validator = FrameValidator(signal_map.codec, accept=signal_map.messages, known=signal_map.frame_ids)
    if t0 is None:
        t0 = frames[0].timestamp if frames else 0.0
    quantities = [q for q in signal_map.bindings if q != row_quantity]
    newest = dict.fromkeys(quantities, math.nan)
    columns = {name: [] for name in ("t", row_quantity, *quantities)}
    for msg in frames:
        if msg.timestamp < t0:
            continue
        checked = validator.check(msg)
        if checked is None:
            continue
        values = signal_map.decode(*checked)
        newest.update({k: v for k, v in values.items() if k != row_quantity})
        if row_quantity not in values:
            continue
        t = msg.timestamp - t0
        if columns["t"] and t <= columns["t"][-1]:
            for column in columns.values():
                column.pop()
        columns["t"].append(t)
        columns[row_quantity].append(values[row_quantity])
        for quantity in quantities:
            columns[quantity].append(newest[quantity])
    return columns, {**validator.rejected, "ignored": validator.ignored}
