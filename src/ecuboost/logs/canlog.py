"""python-can bus logs (``.blf``, ``.asc``) decoded with a DBC: one raster per message, one channel per signal.

Frames go through the CAN layer's one log decoder (``ecuboost.can.log``), which checks each
frame against the DBC (ID, length, E2E, ranges) and counts the rejected ones; a signal's unit
is the DBC's. Time stamps count from the first frame of the log (s). A signal name found in
several messages is also listed as ``MESSAGE.SIGNAL``.
"""

import numpy as np

from ecuboost.can.codec import Codec
from ecuboost.can.database import E2E_SIGNALS, load_database
from ecuboost.can.log import decode_frames, read_log
from ecuboost.errors import DataFormatError
from ecuboost.logs.progress import bar
from ecuboost.logs.rawlog import Channel, RawLog, constant


def read_canlog(path, data=None, dbc=None):
    """Read a BLF/ASC log at ``path`` decoded with ``dbc`` (default: the shipped DBC) into a RawLog."""
    codec = Codec(load_database(dbc))
    frames = read_log(path)
    if not frames:
        raise DataFormatError(f"{path}: the CAN log holds no frame")
    t0 = frames[0].timestamp
    valid, rejected = decode_frames(frames, codec, t0)
    stamps, values = {}, {}
    with bar(len(frames), f"decoding {path.name}", "frame") as progress:
        for count, (timestamp, name, signals) in enumerate(valid):
            stamps.setdefault(name, []).append(timestamp - t0)
            for signal, value in signals.items():
                values.setdefault(name, {}).setdefault(signal, []).append(value)
            if count % 4096 == 0:
                progress.n = count
                progress.refresh()
    if not stamps:
        counts = ", ".join(f"{k} {v}" for k, v in rejected.items() if v)
        raise DataFormatError(f"{path}: no frame of {len(frames)} passed the checks of the DBC ({counts})")
    kind = "BLF" if path.suffix.lower() == ".blf" else "ASC"
    raw = RawLog(str(path), "canlog", f"python-can {kind} log", {})
    for message, times in stamps.items():
        raw.rasters[message] = np.asarray(times)
        units = {s.name: s.unit or "" for s in codec[message].message.signals}
        for signal, series in values[message].items():
            if signal in E2E_SIGNALS:
                continue
            name = signal if signal not in raw.channels else f"{message}.{signal}"
            raw.add(Channel(name, units[signal], constant(np.asarray(series, dtype=np.float64)), message))
            raw.aliases[f"{message}.{signal}"] = name
    decoded = sum(len(times) for times in stamps.values())
    rejected_text = ", ".join(f"{k} {v}" for k, v in rejected.items() if v)
    raw.info = {"frames": {"logged": len(frames), "decoded": decoded, **{k: v for k, v in rejected.items() if v}}}
    if rejected_text:
        raw.notes.append(f"{path}: {decoded} of {len(frames)} frames decoded; rejected by the DBC checks: "
                         f"{rejected_text}")
    return raw
