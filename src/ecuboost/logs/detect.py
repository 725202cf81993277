"""A file's log format from its first bytes; the extension only breaks ties (noted if it disagrees)."""

import re

from ecuboost.errors import DataFormatError
from ecuboost.measured import SCHEMA_UNITS

HEAD_BYTES = 65536
EXTENSIONS = {".mlg": "mlg", ".msl": "text", ".mf4": "mdf", ".mdf": "mdf", ".dat": "mdf", ".mat": "mat",
              ".blf": "blf", ".asc": "asc", ".csv": "text", ".txt": "text", ".tsv": "text", ".log": "text"}
IDENTIFIER = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"


def _is_number(cell):
    """Whether a CSV cell is a number, nan or empty."""
    try:
        float(cell.strip() or "nan")
    except ValueError:
        return False
    return True


def _text_kind(text, suffix):
    """Kind of a text log: 'asc', 'schema', 'mhd', 'msl' or 'delimited'."""
    lowered = text[:4096].lower()
    if "base hex" in lowered or lowered.startswith("date "):
        return "asc"
    lines = [line for line in text.splitlines() if line.strip()]
    if not lines:
        return "delimited"
    if lines[0].startswith("#"):
        return "mhd"
    cells = [cell.strip() for cell in lines[0].split(",")]
    numeric_below = len(lines) < 2 or all(_is_number(cell) for cell in lines[1].split(","))
    if ("t" in cells and all(IDENTIFIER.match(c) for c in cells) and len(set(cells) & set(SCHEMA_UNITS)) >= 2
            and numeric_below):
        return "schema"
    if "\t" in lines[0] or (len(lines) > 1 and lines[0].startswith('"') and "\t" in lines[-1]):
        return "msl" if suffix == ".msl" or lines[0].startswith('"') else "delimited"
    return "delimited"


def detect(path, head):
    """Log kind from first bytes ``head``; DataFormatError if unsupported."""
    suffix = path.suffix.lower()
    if head.startswith(b"MLVLG"):
        return "mlg"
    if head.startswith((b"MDF     ", b"UnFinMF ")):
        return "mdf"
    if head.startswith(b"MATLAB 5.0 MAT-file"):
        return "mat5"
    if head.startswith(b"MATLAB 7.3 MAT-file") or head[512:520] == HDF5_SIGNATURE:
        return "mat73"
    if head.startswith(b"LOGG"):
        return "blf"
    if not head.strip():
        raise DataFormatError(f"{path}: empty file")
    if b"\0" in head:
        raise DataFormatError(f"{path}: byte offset 0: binary content that is no log format ecuboost reads "
                              f"(MLVLG .mlg, MDF 3/4, MATLAB .mat, BLF)")
    for encoding in ("utf-8", "cp1252"):
        try:
            text = head.decode(encoding)
            break
        except UnicodeDecodeError as exc:
            if exc.start > len(head) - 4:  # a character cut by the end of the head
                text = head[:exc.start].decode(encoding)
                break
    else:
        raise DataFormatError(f"{path}: neither a binary log ecuboost reads nor text")
    return _text_kind(text, suffix)
