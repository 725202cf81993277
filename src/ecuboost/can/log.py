"""Bus logs (python-can .asc/.blf/.mf4) read with integrity checked and decoded through the DBC.

Truncated or corrupt BLF/ASC are refused naming byte or line; bad frames are counted, not decoded.
"""

import math
import struct
import zlib
from pathlib import Path

import can
from can.io.blf import BLFParseError

from ecuboost.can.validation import FrameValidator
from ecuboost.errors import DataFormatError
from ecuboost.inputfile import check_regular

BLF_HEADER_BYTES = 144
"""Size of a BLF file header; a writer that closed its file wrote the whole file size into it."""


class _CountedLines:
    """A text file's lines, counting them for error positions."""

    def __init__(self, handle):
        self.handle = handle
        self.line = 0
        self.last = ""

    def __iter__(self):
        """Self; readers loop more than once, the count goes on."""
        return self

    def __next__(self) -> str:
        """Next line, counted."""
        self.last = next(self.handle)
        self.line += 1
        return self.last

    def close(self) -> None:
        """Close the file."""
        self.handle.close()


def _span(frames) -> str:
    """'N frames up to t = X s' of the frames read so far."""
    if not frames:
        return "0 frames"
    return f"{len(frames)} frames up to t = {frames[-1].timestamp - frames[0].timestamp:.6g} s"


def _read_blf(path, size):
    """Frames of BLF ``path`` (``size`` bytes); DataFormatError if corrupt or truncated."""
    frames = []
    with open(path, "rb") as handle:
        try:
            reader = can.BLFReader(handle)
        except (BLFParseError, struct.error) as exc:
            raise DataFormatError(f"{path}: not a BLF file (bad file header: {exc or 'no LOGG signature'})") from None
        try:
            frames.extend(reader)
        except (BLFParseError, struct.error, zlib.error, ValueError) as exc:
            raise DataFormatError(f"{path}: corrupt BLF in the object ending at byte {handle.tell()} of {size}: "
                                  f"{exc or 'bad object signature'}; read {_span(frames)}") from None
    if reader.file_size <= BLF_HEADER_BYTES and size > BLF_HEADER_BYTES:
        raise DataFormatError(f"{path}: incomplete BLF: its writer never closed it (no size in the header); "
                              f"{size} bytes, read {_span(frames)}")
    if reader.file_size > size:
        raise DataFormatError(f"{path}: truncated BLF: {size} of {reader.file_size} bytes "
                              f"({100 * size / reader.file_size:.3g} %), read {_span(frames)}")
    return frames


def _read_asc(path, size):
    """Frames of ASC ``path``; DataFormatError naming the line if corrupt or truncated."""
    frames = []
    with open(path, encoding="utf-8", errors="strict") as handle:
        lines = _CountedLines(handle)
        try:
            frames.extend(can.ASCReader(lines))
        except (ValueError, IndexError) as exc:  # UnicodeDecodeError is a ValueError
            raise DataFormatError(f"{path}: line {lines.line}: not an ASC frame or event ({exc}); "
                                  f"read {_span(frames)}") from None
    if lines.last.strip().lower() != "end triggerblock":
        raise DataFormatError(f"{path}: truncated ASC: no 'End TriggerBlock' after line {lines.line} "
                              f"({size} bytes), read {_span(frames)}")
    return frames


def read_log(path, kind=None):
    """Frames of a python-can log; DataFormatError naming file and position if unreadable.

    ``kind`` ('blf', 'asc', 'mf4', from content) wins over the extension.
    """
    path = Path(path)
    check_regular(path, DataFormatError)
    try:
        size = path.stat().st_size
        if path.is_dir():
            raise DataFormatError(f"{path}: is a directory, expected a CAN log file")
        kind = kind or path.suffix.lower().lstrip(".")
        if kind == "blf":
            return _read_blf(path, size)
        if kind == "asc":
            return _read_asc(path, size)
        if kind == "mf4" and path.suffix.lower() != ".mf4":
            return list(can.io.MF4Reader(str(path)))
        return list(can.LogReader(str(path)))
    except DataFormatError:
        raise
    except FileNotFoundError:
        raise DataFormatError(f"{path}: no such file") from None
    except OSError as exc:
        raise DataFormatError(f"{path}: cannot read CAN log: {exc.strerror or exc}") from None
    except (ValueError, can.CanError) as exc:
        raise DataFormatError(f"{path}: cannot read CAN log: {exc}") from None


def decode_log(frames, signal_map, t0=None, row_quantity="p_ic"):
    """(columns, rejection counts, row counts) of ``frames`` through ``signal_map``.

    A row per ``row_quantity`` frame, others at their newest value (NaN before); t (s) from ``t0``.
    Row counts: ``merged`` (same stamp, newer kept), ``out_of_order`` (left out).
    """
    validator = FrameValidator(signal_map.codec, accept=signal_map.messages, known=signal_map.frame_ids)
    if t0 is None:
        t0 = frames[0].timestamp if frames else 0.0
    quantities = [q for q in signal_map.bindings if q != row_quantity]
    newest = dict.fromkeys(quantities, math.nan)
    columns = {name: [] for name in ("t", row_quantity, *quantities)}
    order = {"merged": 0, "out_of_order": 0}
    for msg in frames:
        if msg.timestamp < t0:
            continue
        checked = validator.check(msg)
        if checked is None:
            continue
        values = signal_map.decode(*checked)
        newest.update({k: v for k, v in values.items() if k != row_quantity})
        if row_quantity not in values:
            continue
        t = msg.timestamp - t0
        if columns["t"] and t < columns["t"][-1]:
            order["out_of_order"] += 1  # its row would send t backwards: left out, counted
            continue
        if columns["t"] and t == columns["t"][-1]:
            order["merged"] += 1  # the same instant twice: the newer frame's row stands for both
            for column in columns.values():
                column.pop()
        columns["t"].append(t)
        columns[row_quantity].append(values[row_quantity])
        for quantity in quantities:
            columns[quantity].append(newest[quantity])
    return columns, {**validator.rejected, "ignored": validator.ignored}, order
