"""The entry point for measured data: any supported log through a channel map to schema columns."""

import mmap
import os
from pathlib import Path

from ecuboost.errors import ChannelMapError, DataFormatError
from ecuboost.inputfile import check_regular
from ecuboost.logs import channelmap, mapping, readers
from ecuboost.logs.detect import EXTENSIONS, HEAD_BYTES, detect
from ecuboost.logs.mdf import is_bus_log
from ecuboost.measured import SCHEMA_UNITS

TEXT_KINDS = ("schema", "mhd", "delimited", "msl")
"""Kinds read as text: their trailing NUL padding is cut off before reading."""


NUL_SCAN_BYTES = 1 << 20


def _without_trailing_nuls(data) -> tuple:
    """(``data`` without trailing NULs, their count)."""
    if not data or data[-1:] != b"\0":
        return data, 0
    end = len(data)
    while end > 0:
        start = max(0, end - NUL_SCAN_BYTES)
        chunk = bytes(data[start:end]).rstrip(b"\0")
        if chunk:
            end = start + len(chunk)
            break
        end = start
    return data[:end], len(data) - end


def read_raw(path, dbc=None, signals=None):
    """RawLog of any supported log at ``path``, format from content; ``dbc``/``signals`` for bus logs."""
    path = Path(path)
    check_regular(path, DataFormatError)
    try:
        with open(path, "rb") as handle:
            size = os.fstat(handle.fileno()).st_size
            data = mmap.mmap(handle.fileno(), 0, access=mmap.ACCESS_READ) if size else b""
    except FileNotFoundError:
        raise DataFormatError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise DataFormatError(f"{path}: is a directory, expected a log file") from None
    text, padding = _without_trailing_nuls(data)
    kind = detect(path, text[:HEAD_BYTES])
    if kind == "mdf" and is_bus_log(path):
        kind = "mf4"
    if kind in TEXT_KINDS:
        data = text
    padding = padding if kind in TEXT_KINDS else 0  # binary formats read their bytes as they are
    raw = readers.read(kind, path, data, dbc=dbc, signals=signals)
    if padding and kind in TEXT_KINDS:
        raw.notes.append(f"{path}: {padding} NUL bytes after the last text (a logger's preallocated file); ignored")
    expected = EXTENSIONS.get(path.suffix.lower())
    family = "text" if kind in TEXT_KINDS else "mat" if kind.startswith("mat") else "mdf" if kind == "mf4" else kind
    if expected and expected != family:
        raw.notes.append(f"{path}: the extension says {path.suffix} but the content is {raw.format}; read as such")
    return raw


def choose_map(raw):
    """First built-in map whose [match] fits ``raw``, else one for schema-named channels."""
    for cmap in sorted(channelmap.builtin_maps(), key=lambda m: -len(m.match)):
        if raw.kind in cmap.kinds and all(any(raw.find(n) for n in names) for names in cmap.match):
            return cmap
    if raw.kind == "schema":
        return channelmap.identity(list(raw.channels), f"the schema columns of {raw.path}")
    named = [name for name in raw.channels if name in SCHEMA_UNITS]
    if len([n for n in named if n != "t"]) >= 2:
        return channelmap.identity(named, f"the schema-named channels of {raw.path}")
    raise ChannelMapError(f"{raw.path}: no built-in channel map fits this {raw.format} log: write one and pass "
                          f"--channels MAP.toml ('ecuboost channels {raw.path}' lists the channels and a starter map)")


def read_log(path, channels=None, record=None, required=("t",), dbc=None, signals=None):
    """MeasuredData (schema units) of ``path`` through ``channels`` (path, ChannelMap, None: built-in)."""
    raw = read_raw(path, dbc, signals)
    if channels is None:
        cmap = choose_map(raw)
    elif isinstance(channels, channelmap.ChannelMap):
        cmap = channels
    else:
        cmap = channelmap.load(channels)
    return mapping.apply(raw, cmap, record, required)
