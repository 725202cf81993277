"""A log file's channels as the file names them: samples, the file's units, time stamps, notes.

Every format reader returns a :class:`RawLog`; the channel map (``ecuboost.logs.mapping``) turns
it into schema columns. Row formats (CSV, ``.msl``, ``.mlg``, ``.mat``) keep all channels on the
file's rows, raster ``""``; formats with a master time per raster (MDF, CAN logs) put each
channel on a named raster whose time stamps (s) are in ``rasters``.
"""

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np


@dataclass(frozen=True)
class Channel:
    """One channel: name and unit as in the file ('' if none), a loader of its samples, its raster name, unit implied
    by the format, and its number of samples where the format tells it before decoding (None: unknown)."""

    name: str
    unit: str
    load: object
    raster: str = ""
    unit_implied: bool = False
    size: int = None

    @cached_property
    def values(self):
        """The channel's samples as a float64 array (decoded on first use)."""
        return np.asarray(self.load(), dtype=np.float64)


def constant(values):
    """Return a loader that gives the already decoded array ``values``."""
    return lambda: values


@dataclass
class RawLog:
    """The channels of one log file, with the format's own time stamps and what reading it noticed."""

    path: str
    kind: str
    format: str
    channels: dict
    rasters: dict = field(default_factory=dict)
    aliases: dict = field(default_factory=dict)
    time_channel: str = ""
    notes: list = field(default_factory=list)
    markers: list = field(default_factory=list)
    info: dict = field(default_factory=dict)
    header: str = ""
    row_name: object = None
    prefetch: object = None

    def add(self, channel):
        """Add ``channel`` (a Channel) under its name."""
        self.channels[channel.name] = channel

    def find(self, name):
        """Return the Channel called ``name`` or one of its aliases (exactly, else in any case if that is unique), or None."""
        if name in self.channels:
            return self.channels[name]
        if name in self.aliases:
            return self.channels[self.aliases[name]]
        folded = {self.aliases.get(n, n) for n in self.names() if n.lower() == name.lower()}
        return self.channels[folded.pop()] if len(folded) == 1 else None

    def names(self):
        """Every name a channel answers to: the file's names, then the aliases."""
        return list(self.channels) + [a for a in self.aliases if a not in self.channels]

    def raster_time(self, raster):
        """Time stamps (s) of ``raster`` as a float64 array, or None if the raster has none."""
        stamps = self.rasters.get(raster)
        if stamps is None:
            return None
        if callable(stamps):
            stamps = self.rasters[raster] = np.asarray(stamps(), dtype=np.float64)
        return stamps

    def row(self, index, raster=""):
        """Where sample ``index`` of ``raster`` sits in the file, for messages ('line 12', 'record 7 at byte 4100')."""
        if self.row_name is not None and raster == "":
            return self.row_name(index)
        return f"sample {index + 1}" + (f" of {raster}" if raster else "")
