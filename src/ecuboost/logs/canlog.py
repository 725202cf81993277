"""python-can bus logs (``.blf``, ``.asc``, ``.mf4``) decoded through a signal map: one channel per quantity.

Frames go through the CAN layer's one log decoder (``ecuboost.can.log.decode_log``), which checks
each frame against the DBC (ID, length, E2E, ranges), counts the rejected ones and holds each
quantity's newest value on the rows of the row quantity's frames (``p_ic`` where mapped). The
signal map (``ecuboost.can.signalmap``; default: the shipped ``ecuboost.dbc`` contract, else
``--dbc THEIRS.dbc --signals MAP.toml``) names the quantities and converts them into their schema
units. Time stamps count from the first frame of the log (s).
"""

import numpy as np

from ecuboost.can.log import decode_log, read_log
from ecuboost.can.signalmap import open_signal_map
from ecuboost.errors import DataFormatError
from ecuboost.logs.progress import bar
from ecuboost.logs.rawlog import Channel, RawLog, constant
from ecuboost.measured import SCHEMA_UNITS

ROW_QUANTITY = "p_ic"


def _schema_units(quantities) -> dict:
    """Every quantity a log's map names, in its schema unit ("" outside the schema: read as logged)."""
    return {q: SCHEMA_UNITS.get(q, "") for q in quantities}


def read_canlog(path, data=None, dbc=None, signals=None, kind=None):
    """Read a CAN bus log at ``path`` (``kind`` 'blf', 'asc' or 'mf4' from its content, else from its extension)
    through signal map (``dbc``, ``signals``) into a RawLog of rows."""
    bus = open_signal_map(dbc, signals, _schema_units)
    frames = read_log(path, kind)
    if not frames:
        raise DataFormatError(f"{path}: the CAN log holds no frame")
    row = ROW_QUANTITY if ROW_QUANTITY in bus else next(iter(bus.bindings))
    with bar(frames, f"decoding {path.name}", "frame") as progress:
        columns, counts, order = decode_log(progress, bus, frames[0].timestamp, row)
    if not columns["t"]:
        found = ", ".join(f"{k} {v}" for k, v in counts.items() if v) or "none rejected"
        raise DataFormatError(f"{path}: no valid frame carrying {row} ({bus.codec[bus.bindings[row].message].name}) "
                              f"among {len(frames)} frames ({found})")
    raw = RawLog(str(path), "canlog", f"python-can {path.suffix.lstrip('.').upper()} bus log", {},
                 time_channel="t", row_name=lambda i: f"{bus.bindings[row].message} frame {i + 1}")
    for name, values in columns.items():
        unit = "s" if name == "t" else SCHEMA_UNITS.get(name, "")
        raw.add(Channel(name, unit, constant(np.asarray(values, dtype=np.float64))))
    raw.info = {"frames": {"logged": len(frames), "rows": len(columns["t"]), **{k: v for k, v in counts.items() if v}}}
    if any(order.values()):
        raw.info["frames"].update({f"rows_{k}": v for k, v in order.items() if v})
        raw.notes.append(f"{path}: {order['merged']} frames of {bus.bindings[row].message} repeat the time stamp of "
                         f"the one before (the newer one's row kept), {order['out_of_order']} are stamped before it "
                         f"(their rows left out)")
    rejected = {k: v for k, v in counts.items() if v and k != "ignored"}
    if rejected:
        raw.notes.append(f"{path}: frames rejected by the DBC checks: "
                         + ", ".join(f"{k} {v}" for k, v in rejected.items()))
    return raw
