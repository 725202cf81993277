"""A log's channels as the file names them: samples, units, rasters' time stamps, notes.

Row formats keep every channel on raster ``""``; MDF and CAN logs name each raster (``rasters``, s).
"""

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np


@dataclass(frozen=True)
class Channel:
    """One channel: file name and unit ('' if none), loader, raster, format unit, samples if known."""

    name: str
    unit: str
    load: object
    raster: str = ""
    unit_implied: bool = False
    size: int = None

    @cached_property
    def values(self):
        """Samples as float64, decoded on first use."""
        return np.asarray(self.load(), dtype=np.float64)


def constant(values):
    """Loader of the decoded array ``values``."""
    return lambda: values


@dataclass
class RawLog:
    """The channels of one log file, its time stamps and notes."""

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
        """Add ``channel`` under its name."""
        self.channels[channel.name] = channel

    def find(self, name):
        """Channel named ``name`` or alias (exact, else unique case-insensitive), or None."""
        if name in self.channels:
            return self.channels[name]
        if name in self.aliases:
            return self.channels[self.aliases[name]]
        folded = {self.aliases.get(n, n) for n in self.names() if n.lower() == name.lower()}
        return self.channels[folded.pop()] if len(folded) == 1 else None

    def names(self):
        """Every name: file names, then aliases."""
        return list(self.channels) + [a for a in self.aliases if a not in self.channels]

    def raster_time(self, raster):
        """Time stamps (s) of ``raster``, or None."""
        stamps = self.rasters.get(raster)
        if stamps is None:
            return None
        if callable(stamps):
            stamps = self.rasters[raster] = np.asarray(stamps(), dtype=np.float64)
        return stamps

    def row(self, index, raster=""):
        """Where sample ``index`` of ``raster`` sits, for messages ('line 12')."""
        if self.row_name is not None and raster == "":
            return self.row_name(index)
        return f"sample {index + 1}" + (f" of {raster}" if raster else "")
