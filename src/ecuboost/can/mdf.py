"""MDF4 bus logs: the raw frames plus asammdf-decoded signals in the same file."""

import os
from pathlib import Path

from ecuboost.errors import DataFormatError


def add_decoded_signals(path, dbc_path) -> int:
    """Append the signals of MDF4 log ``path`` decoded with ``dbc_path``; their count."""
    from asammdf import MDF

    path = Path(path)
    partial = path.with_name(path.stem + ".partial.mf4")
    try:
        with MDF(str(path)) as raw:
            decoded = raw.extract_bus_logging({"CAN": [(str(dbc_path), 0)]})
            count = sum(len(group.channels) - 1 for group in decoded.groups)  # minus each group's time channel
            partial = Path(MDF.stack([raw, decoded]).save(str(partial), overwrite=True))
    except (OSError, ValueError) as exc:
        partial.unlink(missing_ok=True)
        raise DataFormatError(f"{path}: cannot decode the MDF4 bus log with {dbc_path}: {exc}") from exc
    os.replace(partial, path)
    return count
