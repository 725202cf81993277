"""MDF 3 and 4 measurement files (INCA, CANape, …) through asammdf: channels by name, units from the file.

Each channel group is a raster with its own master time (s); a channel's name is the file's,
and a name found in several groups is listed once per group after the first as
``NAME (group G)``. Channels are read on demand, all channels a map needs in one pass.
"""

import gc
import logging
import sys

import numpy as np

from ecuboost.errors import DataFormatError
from ecuboost.logs.rawlog import Channel, RawLog


def _unit(channel):
    """The unit of an asammdf channel: its own (MDF 4), else its conversion's (MDF 3)."""
    unit = getattr(channel, "unit", "") or ""
    if not unit and channel.conversion is not None:
        unit = getattr(channel.conversion, "unit", "") or ""
    return unit.strip()


def _from_asammdf(unraisable) -> bool:
    """Tell whether an exception Python could not raise (a ``__del__``'s) comes from asammdf's own code."""
    return getattr(unraisable.object, "__module__", "").startswith("asammdf")


def _open(path):
    """Open ``path`` with asammdf; return (MDF, None), or (None, the reason) for a file it cannot open.

    The half-built object asammdf leaves behind then fails in its ``__del__`` (a traceback on stderr
    after the one-line error); it is collected here, with that noise and asammdf's own log lines silenced.
    """
    from asammdf import MDF

    hook, logger = sys.unraisablehook, logging.getLogger("asammdf")
    sys.unraisablehook = lambda unraisable: None if _from_asammdf(unraisable) else hook(unraisable)
    logger.disabled = True  # its own ERROR lines on stderr: the one-line error says it
    try:
        try:
            return MDF(str(path)), None
        except Exception as exc:  # asammdf raises many types for damaged files
            reason = str(exc) or type(exc).__name__
        gc.collect()
        return None, reason
    finally:
        sys.unraisablehook, logger.disabled = hook, False


def _cycles(group):
    """Return the records of an asammdf channel group (samples of each of its channels), None if it does not say."""
    cycles = getattr(getattr(group, "channel_group", None), "cycles_nr", None)
    return int(cycles) if isinstance(cycles, int) else None


def is_bus_log(path):
    """Tell whether the MDF file at ``path`` holds CAN bus frames (ASAM bus logging) rather than signals."""
    mdf, _ = _open(path)
    if mdf is None:
        return False  # read_mdf reports why
    with mdf:
        return any(name.startswith("CAN_DataFrame") for name in mdf.channels_db)


def read_mdf(path, data=None):
    """Read an MDF file at ``path`` into a RawLog: one raster per channel group ('group G')."""
    mdf, reason = _open(path)
    if mdf is None:
        raise DataFormatError(f"{path}: not a readable MDF file: {reason}")
    cache = {}
    raw = RawLog(str(path), "mdf", f"MDF {mdf.version}", {})

    def fetch(keys):
        """Read the (name, group, index) ``keys`` not yet cached in one asammdf pass."""
        todo = [key for key in keys if key not in cache]
        if not todo:
            return
        try:
            signals = mdf.select(todo, ignore_value2text_conversions=True)
        except Exception as exc:  # asammdf raises many types for damaged data blocks
            raise DataFormatError(f"{path}: cannot read channels {[k[0] for k in todo]}: {exc}") from None
        for key, signal in zip(todo, signals):
            samples = np.asarray(signal.samples)
            if samples.ndim != 1 or not np.issubdtype(samples.dtype, np.number):
                raise DataFormatError(f"{path}: channel {key[0]!r} (group {key[1]}) is not a numeric signal")
            cache[key] = samples.astype(np.float64)
            raster = f"group {key[1]}"
            if raster not in cache:
                cache[raster] = np.asarray(signal.timestamps, dtype=np.float64)

    keys = {}

    def loader(key):
        """The loader of channel ``key``'s samples."""
        return lambda: (fetch([key]), cache[key])[1]

    def master(group, key):
        """The loader of ``group``'s time stamps (s), read along with channel ``key``."""
        return lambda: (fetch([key]), cache[f"group {group}"])[1]

    for group_index, group in enumerate(mdf.groups):
        master_index = mdf.masters_db.get(group_index)
        for index, channel in enumerate(group.channels):
            if index == master_index:
                continue
            name = channel.name if channel.name not in raw.channels else f"{channel.name} (group {group_index})"
            keys[name] = (channel.name, group_index, index)
            raw.add(Channel(name, _unit(channel), loader(keys[name]), f"group {group_index}",
                            size=_cycles(group)))
            raw.rasters.setdefault(f"group {group_index}", master(group_index, keys[name]))
    raw.prefetch = lambda channels: fetch([keys[c.name] for c in channels])
    if not raw.channels:
        raise DataFormatError(f"{path}: the MDF file has no channels besides its time masters")
    return raw
