"""A bus log (python-can ``.asc`` / ``.blf``) decoded through the DBC into measured-data columns.

One row per ``EngineSensors`` frame (the ECU's sampling of the plant); every other signal is the
value of its newest frame at that moment (NaN before the first). Time t (s) counts from
``t0`` (a log timestamp, default the first frame). Frames that fail the DBC checks are skipped and
counted, never decoded into the table.
"""

import math

import can

from ecuboost.can.database import ENGINE_SENSORS
from ecuboost.can.validation import FrameValidator
from ecuboost.errors import DataFormatError

EXTRA_COLUMNS = ("wg_dc", "p_ref", "p_wg", "wg_pos", "p_ac", "p_bc", "p_im", "m_air", "w_tc", "T_amb",
                 "u_ff", "P", "I", "D", "ecu_mode", "ecu_faults", "sat", "frames_rejected", "deadline_misses",
                 "N_req", "throttle_req")
"""Signals carried into each row from the newest frame of their message."""

SENSOR_COLUMNS = ("p_ic", "N", "throttle", "p_amb")


def read_log(path):
    """Return the frames of a python-can log file; raise DataFormatError naming the file if unreadable."""
    try:
        return list(can.LogReader(str(path)))
    except (OSError, ValueError, can.CanError) as exc:
        raise DataFormatError(f"{path}: cannot read CAN log: {exc}") from exc


def decode_log(frames, codec, t0=None):
    """Return (columns dict of lists, rejected counts) for log ``frames`` decoded with ``codec``."""
    names = [m.name for m in codec.db.messages]
    validator = FrameValidator(codec, accept=names)
    if t0 is None:
        t0 = frames[0].timestamp if frames else 0.0
    newest = dict.fromkeys(EXTRA_COLUMNS, math.nan)
    columns = {name: [] for name in ("t", *SENSOR_COLUMNS, *EXTRA_COLUMNS)}
    for msg in frames:
        if msg.timestamp < t0:
            continue
        checked = validator.check(msg)
        if checked is None:
            continue
        name, values = checked
        if name != ENGINE_SENSORS:
            newest.update({k: v for k, v in values.items() if k in newest})
            continue
        t = msg.timestamp - t0
        if columns["t"] and t <= columns["t"][-1]:
            for column in columns.values():
                column.pop()
        columns["t"].append(t)
        for signal in SENSOR_COLUMNS:
            columns[signal].append(values[signal])
        for signal in EXTRA_COLUMNS:
            columns[signal].append(newest[signal])
    return columns, dict(validator.rejected)

