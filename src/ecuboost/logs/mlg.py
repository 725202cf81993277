"""MegaLogViewer binary logs (``.mlg``, MLVLG v1 and v2, big-endian), decoded with numpy.

Physical value = (raw + transform) × scale; bit fields (types 10-12) as unsigned integers.
Record checksum = sum of its bytes mod 256. Layout: docs/logs.md.
"""

import struct

import numpy as np

from ecuboost.errors import DataFormatError
from ecuboost.logs.rawlog import Channel, RawLog

MAGIC = b"MLVLG\0"
HEADERS = {1: struct.Struct(">6shIHIHH"), 2: struct.Struct(">6shIIIHH")}
DESCRIPTOR = struct.Struct(">B34s10sBffb")
CATEGORY_BYTES = 34
FIELD_TYPES = {0: "u1", 1: "i1", 2: ">u2", 3: ">i2", 4: ">u4", 5: ">i4", 6: ">i8", 7: ">f4",
               10: "u1", 11: ">u2", 12: ">u4"}
"""Field type code -> numpy type of its raw value (10, 11, 12: 8, 16 and 32-bit bit fields)."""
BIT_FIELDS = (10, 11, 12)
BLOCK_HEADER = 4
MARKER_BYTES = BLOCK_HEADER + 50
SCAN_BLOCKS = 65536
"""Blocks whose type bytes are checked at once when looking for the end of a run of records."""
STAMP_S = 1e-5
"""Seconds per count of a block's uint16 time stamp."""
TIME_FIELD = "Time"


def _text(raw):
    """NUL-padded bytes as text."""
    return raw.split(b"\0", 1)[0].decode("latin-1").strip()


def _descriptors(path, data, version, count, start):
    """[(name, units, numpy type, scale, transform)] of ``count`` descriptors at ``start``."""
    size = DESCRIPTOR.size + (CATEGORY_BYTES if version == 2 else 0)
    if start + count * size > len(data):
        raise DataFormatError(f"{path}: byte offset {start}: {count} field descriptors of {size} bytes "
                              f"run past the end of the file ({len(data)} bytes)")
    fields = []
    for index in range(count):
        at = start + index * size
        kind, name, units, _style, scale, transform, _digits = DESCRIPTOR.unpack_from(data, at)
        if kind not in FIELD_TYPES:
            raise DataFormatError(f"{path}: byte offset {at}: field {index + 1} has unknown type {kind} "
                                  f"(known: {sorted(FIELD_TYPES)})")
        if kind in BIT_FIELDS:
            scale, transform = 1.0, 0.0
        elif not (np.isfinite(scale) and np.isfinite(transform)):
            raise DataFormatError(f"{path}: byte offset {at}: field {_text(name)!r} has scale {scale} and "
                                  f"transform {transform}")
        fields.append((_text(name) or f"field {index + 1}", _text(units), FIELD_TYPES[kind], scale, transform))
    return fields, start + count * size


def _block_dtype(fields):
    """Structured dtype of a record block: header, fields, checksum."""
    names, formats, offsets, at = ["type", "counter", "stamp"], ["u1", "u1", ">u2"], [0, 1, 2], BLOCK_HEADER
    for index, (_, _, kind, _, _) in enumerate(fields):
        names.append(f"f{index}")
        formats.append(kind)
        offsets.append(at)
        at += np.dtype(kind).itemsize
    names.append("crc")
    formats.append("u1")
    offsets.append(at)
    return np.dtype({"names": names, "formats": formats, "offsets": offsets, "itemsize": at + 1}), at - BLOCK_HEADER


def _run_length(raw, at, stride):
    """Consecutive record blocks from byte ``at``, scanned SCAN_BLOCKS at a time."""
    most = (raw.size - at) // stride
    count = 0
    while count < most:
        chunk = raw[at + count * stride:at + min(most, count + SCAN_BLOCKS) * stride:stride]
        others = np.flatnonzero(chunk)
        if others.size:
            return count + int(others[0])
        count += chunk.size
    return most


def _runs(path, data, begin, stride, notes):
    """(byte offset, count) runs of record blocks from ``begin``, and the markers between."""
    raw = np.frombuffer(data, dtype=np.uint8)
    runs, markers, rows, at = [], [], 0, begin
    while at < raw.size:
        kind = raw[at]
        if kind == 0:
            count = _run_length(raw, at, stride)
            if count == 0:
                break
            runs.append((at, count))
            rows += count
            at += count * stride
        elif kind == 1:
            if at + MARKER_BYTES > raw.size:
                break
            markers.append((rows, _text(bytes(raw[at + BLOCK_HEADER:at + MARKER_BYTES]))))
            at += MARKER_BYTES
        else:
            raise DataFormatError(f"{path}: byte offset {at}: block type {kind}, expected 0 (record) or 1 (marker)")
    if at < raw.size:
        notes.append(f"{path}: byte offset {at}: {raw.size - at} bytes of an incomplete last block ignored")
    if rows == 0:
        raise DataFormatError(f"{path}: byte offset {begin}: no data record")
    return runs, markers


class _Records:
    """Record blocks as uint8 rows; fields decoded in one pass over their bytes."""

    def __init__(self, data, runs, dtype):
        """View ``runs`` of ``data`` as rows of ``dtype``."""
        self.rows = [np.frombuffer(data, dtype=np.uint8, count=n * dtype.itemsize, offset=at).reshape(n, -1)
                     for at, n in runs]
        self.fields = dtype.fields
        self.cache = {}

    def gather(self, keys):
        """Decode fields ``keys`` not decoded yet to float64."""
        todo = [key for key in dict.fromkeys(keys) if key not in self.cache]
        if not todo:
            return
        low = min(self.fields[key][1] for key in todo)
        high = max(self.fields[key][1] + self.fields[key][0].itemsize for key in todo)
        span = np.concatenate([np.ascontiguousarray(rows[:, low:high]) for rows in self.rows])
        packed = span.view(np.dtype({"names": todo, "formats": [self.fields[key][0] for key in todo],
                                     "offsets": [self.fields[key][1] - low for key in todo],
                                     "itemsize": high - low})).reshape(-1)
        for key in todo:
            self.cache[key] = packed[key].astype(np.float64)

    def values(self, key):
        """Field ``key`` of every record, float64."""
        self.gather([key])
        return self.cache[key]

    def check(self, path, runs, record_bytes, notes):
        """DataFormatError at the first bad checksum; note rolling-counter gaps."""
        for (at, _), rows in zip(runs, self.rows):
            sums = np.add.reduce(rows[:, BLOCK_HEADER:BLOCK_HEADER + record_bytes], axis=1, dtype=np.uint8)
            bad = np.flatnonzero(sums != rows[:, -1])
            if bad.size:
                i = int(bad[0])
                raise DataFormatError(f"{path}: byte offset {at + i * rows.shape[1]}: record checksum "
                                      f"{rows[i, -1]}, but its bytes sum to {sums[i]} (mod 256)")
        counters = np.concatenate([rows[:, 1] for rows in self.rows]).astype(np.int16)
        skipped = int(np.count_nonzero(np.diff(counters) % 256 != 1))
        if skipped:
            notes.append(f"{path}: the block counter skips {skipped} times (blocks lost while logging)")


def read_mlg(path, data):
    """RawLog of MLVLG bytes ``data``: a channel per field, raster '' = block time."""
    if bytes(data[:len(MAGIC)]) != MAGIC or len(data) < len(MAGIC) + 2:
        raise DataFormatError(f"{path}: byte offset 0: not an MLVLG log (magic 'MLVLG\\0' and a version)")
    version = struct.unpack_from(">h", data, 6)[0]
    if version not in HEADERS:
        raise DataFormatError(f"{path}: byte offset 6: MLVLG version {version}, expected 1 or 2")
    header = HEADERS[version]
    if len(data) < header.size:
        raise DataFormatError(f"{path}: byte offset 0: {len(data)} bytes, shorter than the v{version} header")
    _, _, _, _info, begin, record_len, count = header.unpack_from(data, 0)
    fields, end = _descriptors(path, data, version, count, header.size)
    dtype, record_bytes = _block_dtype(fields)
    if record_bytes != record_len:
        raise DataFormatError(f"{path}: byte offset {header.size - 4}: record length {record_len} bytes, "
                              f"but the {count} fields take {record_bytes}")
    if not end <= begin <= len(data):
        raise DataFormatError(f"{path}: byte offset {header.size - 8}: first data block at {begin}, "
                              f"outside {end}..{len(data)}")
    notes = []
    runs, markers = _runs(path, data, begin, dtype.itemsize, notes)
    records = _Records(data, runs, dtype)
    records.check(path, runs, record_bytes, notes)
    starts = np.concatenate([at + dtype.itemsize * np.arange(n) for at, n in runs])

    def loader(index, scale, transform):
        """Loader of field ``index``: (raw + transform) * scale."""
        return lambda: (records.values(f"f{index}") + transform) * scale

    def block_time():
        """Block 10 µs stamps unwrapped, s from the first."""
        steps = np.diff(records.values("stamp")) % 65536
        return np.concatenate([[0.0], np.cumsum(steps) * STAMP_S])

    raw = RawLog(str(path), "mlg", f"MLVLG v{version} (.mlg)", {}, rasters={"": block_time}, notes=notes,
                 markers=markers, row_name=lambda i: f"record {i + 1} (byte offset {starts[i]})")
    keys = {}
    for index, (name, units, _, scale, transform) in enumerate(fields):
        unique, copy = name, 1
        while unique in raw.channels:
            copy += 1
            unique = f"{name} #{copy}"
        if copy > 1:
            notes.append(f"{path}: field {index + 1} repeats the name {name!r}; listed as {unique!r}")
        raw.add(Channel(unique, units, loader(index, scale, transform), size=len(starts)))
        keys[unique] = f"f{index}"
    raw.time_channel = TIME_FIELD if TIME_FIELD in raw.channels else ""
    raw.prefetch = lambda channels: records.gather(["stamp"] + [keys[c.name] for c in channels])
    return raw
