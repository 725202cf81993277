"""What a log holds: channel units, rates and ranges, records, a starter channel map."""

import difflib
from dataclasses import dataclass

import numpy as np

from ecuboost.budget import MEMORY_BYTES
from ecuboost.errors import EcuboostError
from ecuboost import units
from ecuboost.logs import mapping
from ecuboost.measured import SCHEMA_UNITS

GUESSES = {
    "t": ("time", "t", "timestamp", "zeit", "seconds"),
    "N": ("rpm", "engine speed", "engine rpm", "nmot", "n"),
    "p_ic": ("boost", "map", "boost pressure", "manifold absolute pressure", "manifold pressure", "p_ic"),
    "p_ref": ("boost target", "boost: target", "target boost", "boost setpoint", "p_ref"),
    "p_amb": ("baro", "barometer", "baro pressure", "amb pressure", "ambient pressure", "barometric pressure"),
    "T_amb": ("iat", "mat", "intake air temperature", "ambient temperature", "intake temperature"),
    "wg_dc": ("wgdc", "wgdc after pid", "boost duty", "boost: output", "wastegate duty", "wg duty"),
    "throttle": ("tps", "throttle", "throttle position", "throttle angle"),
    "m_air": ("maf", "mass air flow", "air mass flow", "air mass"),
    "wg_pos": ("wastegate position", "wastegate position sensor", "wg position"),
    "w_tc": ("turbo speed", "turbine speed", "turbo rpm", "turbocharger speed"),
}
"""Schema column -> log channel names (lower case) that usually carry it."""


@dataclass(frozen=True)
class ChannelSummary:
    """One channel: name, unit, samples, median rate (Hz, NaN if unknown), min, max."""

    name: str
    unit: str
    samples: int
    rate_hz: float
    low: float
    high: float


def _known(spelling):
    """Unit-table name of ``spelling``, or None."""
    try:
        return units.canonical(spelling)
    except units.UnitError:
        return None


def _rate(stamps):
    """Median rate (Hz) of ``stamps`` (s), NaN if unknown."""
    if stamps is None or stamps.size < 2:
        return float("nan")
    steps = np.diff(stamps)
    steps = steps[steps > 0]
    return 1.0 / float(np.median(steps)) if steps.size else float("nan")


def _row_time(raw):
    """Row time stamps (s): the time channel, else the row stamps."""
    channel = raw.find(raw.time_channel) if raw.time_channel else None
    if channel is None:
        return raw.raster_time("")
    unit = _known(channel.unit or "s")
    if unit is None or units.UNITS[unit][0] != "time":
        return channel.values
    return units.convert(channel.values, unit, "s")


def channels(raw):
    """ChannelSummary per channel, file order; one over the memory budget left undecoded."""
    row_time = None
    out = []
    fitting = [c for c in raw.channels.values() if mapping.decoded_bytes([c]) <= MEMORY_BYTES]
    if raw.prefetch is not None:
        raw.prefetch(fitting)
    decodable = {c.name for c in fitting}
    for channel in raw.channels.values():
        if channel.name not in decodable:
            out.append(ChannelSummary(channel.name, channel.unit, channel.size, float("nan"), *(float("nan"),) * 2))
            continue
        values = channel.values
        if channel.raster:
            rate = _rate(raw.raster_time(channel.raster))
        else:
            row_time = _row_time(raw) if row_time is None else row_time
            rate = _rate(row_time)
        finite = values[np.isfinite(values)]
        low, high = (float(finite.min()), float(finite.max())) if finite.size else (float("nan"),) * 2
        out.append(ChannelSummary(channel.name, channel.unit, values.size, rate, low, high))
    return out


def guess_map(raw):
    """{column: (channel, canonical unit or None)} suggested by channel names."""
    lowered = {}
    for name in raw.names():
        lowered.setdefault(name.lower(), name)
    guessed, used = {}, set()
    for column, names in GUESSES.items():
        hits = [lowered[n] for n in names if n in lowered] or [
            lowered[n] for n in difflib.get_close_matches(column.lower(), list(lowered), n=1, cutoff=0.9)]
        hits = [h for h in hits if raw.find(h).name not in used]
        if hits:
            channel = raw.find(hits[0])
            used.add(channel.name)
            guessed[column] = (hits[0], _known(channel.unit) if channel.unit else None)
    return guessed


def starter_map(raw, cmap=None):
    """Channel-map TOML for ``raw``: ``cmap`` if it applies, else guessed columns."""
    lines = ["[columns]"]
    if cmap is not None:
        for spec, channel in mapping.resolve(raw, cmap):
            options = [f'channel = "{channel.name}"']
            if spec.unit:
                options.append(f'unit = "{spec.unit}"')
            if spec.gauge:
                options.append("gauge = true")
            if spec.missing is not None:
                options.append(f"missing = {spec.missing:g}")
            if (spec.scale, spec.offset) != (1.0, 0.0):
                options.append(f"scale = {spec.scale:g}, offset = {spec.offset:g}")
            text = options[0][len("channel = "):] if len(options) == 1 else f"{{ {', '.join(options)} }}"
            lines.append(f"{spec.column} = {text}")
        if cmap.constants:
            lines += ["", "[constants]"] + [f"{name} = {value:g}" for name, value in cmap.constants.items()]
        return "\n".join(lines) + "\n"
    for column, (name, unit) in guess_map(raw).items():
        note = "" if unit else f"  # unit? the schema wants {SCHEMA_UNITS[column]}"
        text = f'{{ channel = "{name}", unit = "{unit}" }}' if unit else f'"{name}"'
        lines.append(f"{column} = {text}{note}")
    if len(lines) == 1:
        lines.append("# no channel name suggests a schema column: map them by hand (README, 'Bring your own log')")
    return "\n".join(lines) + "\n"


def records(raw, cmap):
    """Records (start, stop, t start s, t end s) of ``raw`` via ``cmap``, or ()."""
    try:
        data = mapping.apply(raw, cmap)
    except EcuboostError:
        return ()
    t = data["t"]
    return tuple((start, stop, float(t[start]), float(t[stop - 1])) for start, stop in data.records)


