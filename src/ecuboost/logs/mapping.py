"""Apply a channel map to a log: channels -> schema columns in schema units, on one time base, split into records.

Each mapped channel becomes raw × scale + offset (a raw value equal to ``missing`` becomes
empty), converted from its unit (the map's, else the file's, else the column's schema unit) to
the schema unit (a column outside the schema keeps its channel's unit, as it is: carried through,
not converted); gauge pressures get ``p_amb`` added. Samples that are not finite (``inf`` cells)
and samples no quantity of the column can physically be (``ecuboost.measured.PHYSICAL``: a
negative absolute pressure, temperature or speed, a duty beyond 0..100 %) are masked, counted and named in a warning; a finite sample that scale, offset or unit conversion
turn infinite is an error. Rows repeating a time stamp are merged (``timebase.merge_repeated``).
The time base is the ``t`` channel, or,
where the format has time stamps per raster (MDF, CAN logs, the MLVLG block time) and ``t``
is not mapped, the raster of the first mapped column. Channels on another raster are
interpolated linearly onto it, empty outside their own span.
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
    """The names of ``raw``'s channels closest to ``name`` (same last path part, then difflib), for messages."""
    names = raw.names()
    lowered = {n.lower(): n for n in names}
    close = [n for n in names if n.lower().rsplit(".", 1)[-1] == name.lower() and n != name]
    close += [lowered[n] for n in difflib.get_close_matches(name.lower(), list(lowered), n=count, cutoff=0.4)]
    close = list(dict.fromkeys(close))[:count]
    return ", ".join(repr(n) for n in close) if close else f"none close; it has {', '.join(map(repr, names[:8]))}"


def decoded_bytes(channels) -> int:
    """Return the bytes ``channels`` take decoded (float64), counting those whose size the format told before decoding."""
    return sum(8 * channel.size for channel in channels if channel.size is not None)


def resolve(raw, cmap):
    """Return [(ColumnSpec, Channel)] for the map's columns; raise naming a channel the log lacks."""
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
    """The file, channel and column of a mapped channel, for messages."""
    return f"{raw.path}: channel {channel.name!r} (column {spec.column})"


def _unit(spec, channel, raw):
    """The canonical unit of a mapped channel (map, then file or format, then the schema unit), and where it came from."""
    if spec.unit:
        return spec.unit, "map"
    if channel.unit:
        return unit_name(channel.unit, _where(spec, channel, raw), DataFormatError), \
            "format" if channel.unit_implied else "file"
    return SCHEMA_UNITS.get(spec.column), "assumed"


def _values(spec, channel, raw):
    """The channel's samples as the column: missing -> NaN, raw*scale+offset, converted to the schema unit."""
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
    """Return ``values`` with samples the file holds as infinite masked (noted); raise where the map made one."""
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
    """Return (t in s, raster name, t's origin label) for the mapped log."""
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
    """Return the MeasuredData (schema units) that channel map ``cmap`` makes of RawLog ``raw``; record K (1-based) only if given."""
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
    """Refuse pressure columns without a stated unit whose magnitudes fit another unit than kPa (see logs.magnitude)."""
    for spec, channel in found:
        if SCHEMA_UNITS.get(spec.column) == "kPa" and _unit(spec, channel, raw)[1] not in STATED:
            check_pressure(columns[spec.column], spec.column, channel.name, _where(spec, channel, raw))


def _add_ambient(raw, cmap, found, columns):
    """Turn the gauge columns absolute: add p_amb (the mapped column or the constant, kPa)."""
    gauge = [spec.column for spec, _ in found if spec.gauge]
    if not gauge:
        return
    if "p_amb" not in columns:
        raise ChannelMapError(f"{cmap.source}: columns.{gauge[0]} is gauge = true, but there is no p_amb: map a "
                              f"p_amb channel or set [constants] p_amb (kPa)")
    for name in gauge:
        columns[name] = columns[name] + columns["p_amb"]
