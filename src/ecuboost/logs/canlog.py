"""python-can bus logs (.blf, .asc, .mf4) through a signal map: a channel per quantity.

Decoded by ``ecuboost.can.log.decode_log``, rows at the row quantity's frames; t (s) from the first frame.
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
    """Each mapped quantity's schema unit ("" outside the schema)."""
    return {q: SCHEMA_UNITS.get(q, "") for q in quantities}


def read_canlog(path, data=None, dbc=None, signals=None, kind=None):
    """RawLog of bus log ``path`` via signal map (``dbc``, ``signals``); ``kind`` from content."""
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
