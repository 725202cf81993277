"""MDF 3/4 files via asammdf: channels by name, units from the file, a raster per channel group.

A name in several groups is listed again as ``NAME (group G)``.
"""

import gc
import logging
import sys

import numpy as np

from ecuboost.errors import DataFormatError
from ecuboost.logs.rawlog import Channel, RawLog


def _unit(channel):
    """Unit of an asammdf channel: its own (MDF 4), else its conversion's (MDF 3)."""
    unit = getattr(channel, "unit", "") or ""
    if not unit and channel.conversion is not None:
        unit = getattr(channel.conversion, "unit", "") or ""
    return unit.strip()


def _from_asammdf(unraisable) -> bool:
    """Whether an unraisable exception comes from asammdf's code."""
    return getattr(unraisable.object, "__module__", "").startswith("asammdf")


def _open(path):
    """(MDF, None) of ``path``, or (None, reason).

    The half-built object of a failed open is collected here, its ``__del__`` noise silenced.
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
    """Records of an asammdf channel group, None if unknown."""
    cycles = getattr(getattr(group, "channel_group", None), "cycles_nr", None)
    return int(cycles) if isinstance(cycles, int) else None


def is_bus_log(path):
    """Whether the MDF at ``path`` holds CAN frames (ASAM bus logging)."""
    mdf, _ = _open(path)
    if mdf is None:
        return False  # read_mdf reports why
    with mdf:
        return any(name.startswith("CAN_DataFrame") for name in mdf.channels_db)


def read_mdf(path, data=None):
    """RawLog of MDF ``path``: a raster per channel group ('group G')."""
    mdf, reason = _open(path)
    if mdf is None:
        raise DataFormatError(f"{path}: not a readable MDF file: {reason}")
    cache = {}
    raw = RawLog(str(path), "mdf", f"MDF {mdf.version}", {})

    def fetch(keys):
        """Read uncached (name, group, index) ``keys`` in one pass."""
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
        """Loader of channel ``key``."""
        return lambda: (fetch([key]), cache[key])[1]

    def master(group, key):
        """Loader of ``group``'s time stamps (s), read with ``key``."""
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
