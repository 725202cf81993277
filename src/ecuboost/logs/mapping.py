"""A channel map applied to a log: schema columns in schema units, one time base, records.

Units, gauge, masking of non-physical samples and the time base: docs/logs.md.
"""

import difflib

import numpy as np

from ecuboost.budget import check_memory
from ecuboost.errors import ChannelMapError, DataFormatError
from ecuboost.logs import timebase
from ecuboost.logs.channelmap import in_unit, unit_name
from ecuboost.logs.magnitude import check_pressure
from ecuboost.measured import PHYSICAL, SCHEMA_UNITS, MeasuredData, mask_unreadable


def nearest(raw, name, count=5):
    """Channel names of ``raw`` closest to ``name``, for messages."""
    names = raw.names()
    lowered = {n.lower(): n for n in names}
    close = [n for n in names if n.lower().rsplit(".", 1)[-1] == name.lower() and n != name]
    close += [lowered[n] for n in difflib.get_close_matches(name.lower(), list(lowered), n=count, cutoff=0.4)]
    close = list(dict.fromkeys(close))[:count]
    return ", ".join(repr(n) for n in close) if close else f"none close; it has {', '.join(map(repr, names[:8]))}"


def decoded_bytes(channels) -> int:
    """Bytes ``channels`` take as float64, where the format told sizes."""
    return sum(8 * channel.size for channel in channels if channel.size is not None)


def resolve(raw, cmap):
    """[(ColumnSpec, Channel)] of the map; raise naming a missing channel."""
    found = []
    for spec in cmap.columns.values():
        channel = next((raw.find(name) for name in spec.channels if raw.find(name) is not None), None)
        if channel is not None:
            found.append((spec, channel))
        elif not spec.optional:
            wanted = " or ".join(repr(n) for n in spec.channels)
            raise ChannelMapError(f"{cmap.source}: columns.{spec.column}: no channel {wanted} in {raw.path} "
                                  f"(nearest: {nearest(raw, spec.channels[0])})")
    return found


STATED = ("map", "file")
"""Where a unit counts as stated; otherwise ('format': implied by the format, 'assumed': the schema's) magnitudes are checked."""


def _where(spec, channel, raw):
    """File, channel and column, for messages."""
    return f"{raw.path}: channel {channel.name!r} (column {spec.column})"


def _unit(spec, channel, raw):
    """(canonical unit, its origin): map, else file or format, else schema."""
    if spec.unit:
        return spec.unit, "map"
    if channel.unit:
        return unit_name(channel.unit, _where(spec, channel, raw), DataFormatError), \
            "format" if channel.unit_implied else "file"
    return SCHEMA_UNITS.get(spec.column), "assumed"


def _values(spec, channel, raw):
    """Channel samples as the column: missing -> NaN, raw*scale+offset, schema unit."""
    values = channel.values
    if spec.missing is not None:
        values = np.where(values == spec.missing, np.nan, values)
    if spec.scale != 1.0 or spec.offset != 0.0:
        with np.errstate(over="ignore", invalid="ignore"):
            values = values * spec.scale + spec.offset
    target = SCHEMA_UNITS.get(spec.column)
    if not target:  # carried through: its unit is the file's, whatever the unit table knows
        return np.asarray(values, dtype=np.float64), f"{channel.name} [{spec.unit or channel.unit or '-'}]"
    unit, origin = _unit(spec, channel, raw)
    with np.errstate(over="ignore", invalid="ignore"):
        values = np.asarray(in_unit(np.asarray(values, dtype=np.float64), unit, target, _where(spec, channel, raw),
                                    DataFormatError))
    label = f"{channel.name} [{unit or '-'}]" + (" (unit assumed)" if origin == "assumed" else "")
    return np.asarray(values, dtype=np.float64), label


def _masked_infinite(values, spec, channel, raw, notes):
    """``values`` with the file's infinite samples masked (noted); raise where the map made one."""
    infinite = np.isinf(values)
    if not infinite.any():
        return values
    logged = np.isinf(channel.values)
    made = np.flatnonzero(infinite & ~logged)
    if made.size:
        i = int(made[0])
        raise DataFormatError(f"{_where(spec, channel, raw)}: {raw.row(i, channel.raster)}: "
                              f"{channel.values[i]:.9g} becomes {values[i]} through the map's scale, offset or unit")
    notes.append(f"{_where(spec, channel, raw)}: {int(infinite.sum())} infinite samples masked: "
                 f"{timebase.rows_text(np.flatnonzero(infinite), lambda i: raw.row(int(i), channel.raster))}")
    return np.where(infinite, np.nan, values)


def _time_base(raw, cmap, found):
    """(t s, raster name, t's origin) of the mapped log."""
    by_column = {spec.column: (spec, channel) for spec, channel in found}
    if "t" in by_column:
        spec, channel = by_column["t"]
        t, label = _values(spec, channel, raw)
        return t, channel.raster, label
    data = [channel for spec, channel in found]
    if not data:
        raise ChannelMapError(f"{cmap.source}: maps no channel of {raw.path}, only constants")
    raster = data[0].raster
    t = raw.raster_time(raster)
    if t is None:
        guess = raw.time_channel or "Time"
        raise ChannelMapError(f"{cmap.source}: no column 't', and {raw.path} ({raw.format}) has no time stamps of "
                              f"its own: map t to its time channel (nearest to {guess!r}: {nearest(raw, guess)})")
    return t, raster, f"{raster or 'row'} time stamps [s]"


def apply(raw, cmap, record=None, required=("t",)):
    """MeasuredData (schema units) of ``raw`` through ``cmap``; only record K (1-based) if given."""
    found = resolve(raw, cmap)
    check_memory(decoded_bytes([channel for _, channel in found]), "decoding the mapped channels", raw.path)
    if raw.prefetch is not None:
        raw.prefetch([channel for _, channel in found])
    t, raster, t_label = _time_base(raw, cmap, found)
    notes = list(raw.notes)
    timebase.check(t, lambda i: raw.row(i, raster), raw.path)
    columns, origin, spread = {"t": t}, {"t": t_label}, []
    for spec, channel in found:
        if spec.column == "t":
            continue
        values, label = _values(spec, channel, raw)
        values = _masked_infinite(values, spec, channel, raw, notes)
        if channel.raster != raster:
            stamps = raw.raster_time(channel.raster)
            if stamps is None:
                raise DataFormatError(f"{raw.path}: channel {channel.name!r} has no time stamps to place it on t")
            timebase.check(stamps, lambda i, r=channel.raster: raw.row(i, r), raw.path)
            values = timebase.onto(t, stamps, values)
            spread.append(spec.column)
        elif values.size != t.size:
            raise DataFormatError(f"{raw.path}: channel {channel.name!r} has {values.size} samples, t has {t.size}")
        columns[spec.column] = values
        origin[spec.column] = label
    for name, value in cmap.constants.items():
        columns[name] = np.full(t.size, value)
        origin[name] = f"constant {value:g}"
    _add_ambient(raw, cmap, found, columns)
    _check_magnitudes(raw, found, columns)
    notes += mask_unreadable(columns, raw.path, lambda i: raw.row(i, raster), PHYSICAL, "physically impossible")
    columns, _ = timebase.merge_repeated(columns, lambda i: raw.row(i, raster), raw.path, notes)
    t = columns["t"]
    if spread:
        notes.append(f"{raw.path}: {', '.join(spread)} on other rasters than t ({raster or 'rows'}): interpolated "
                     f"linearly onto t, empty outside each channel's span")
    missing = [name for name in required if name not in columns]
    if missing:
        where = f"{raw.header}: " if raw.header else ""
        raise DataFormatError(f"{raw.path}: {where}missing required columns {missing} (have {list(columns)}; "
                              f"channel map: {cmap.source}; --channels MAP.toml maps others)")
    records = timebase.records(t)
    source = raw.path
    if record is not None:
        if not 1 <= record <= len(records):
            raise DataFormatError(f"{raw.path}: --record {record}: the log has {len(records)} record(s) "
                                  f"(pauses over {timebase.PAUSE_S:g} s split it), choose 1..{len(records)}")
        start, stop = records[record - 1]
        columns = {name: values[start:stop] for name, values in columns.items()}
        source = f"{raw.path} record {record}"
        records = ((0, stop - start),)
    return MeasuredData(columns, source, origin=origin, records=tuple(records), warnings=tuple(notes),
                        info=dict(raw.info))


def _check_magnitudes(raw, found, columns):
    """Refuse unit-less pressure columns whose magnitudes fit a unit other than kPa."""
    for spec, channel in found:
        if SCHEMA_UNITS.get(spec.column) == "kPa" and _unit(spec, channel, raw)[1] not in STATED:
            check_pressure(columns[spec.column], spec.column, channel.name, _where(spec, channel, raw))


def _add_ambient(raw, cmap, found, columns):
    """Gauge columns made absolute: + p_amb (kPa)."""
    gauge = [spec.column for spec, _ in found if spec.gauge]
    if not gauge:
        return
    if "p_amb" not in columns:
        raise ChannelMapError(f"{cmap.source}: columns.{gauge[0]} is gauge = true, but there is no p_amb: map a "
                              f"p_amb channel or set [constants] p_amb (kPa)")
    for name in gauge:
        columns[name] = columns[name] + columns["p_amb"]
