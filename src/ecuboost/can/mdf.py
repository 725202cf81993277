"""MDF4 bus logs (asammdf): the raw frames as python-can's MF4Writer stores them, plus the decoded signals.

:func:`add_decoded_signals` decodes a bus log's CAN_DataFrame groups through a DBC with asammdf's
``extract_bus_logging`` (signal names and units from the DBC) and stores those channel groups in the
same file, after the raw ones: python-can's ``can.LogReader`` still reads every frame, and an MDF
tool shows the signals by name.
"""

import os
from pathlib import Path

from ecuboost.errors import DataFormatError


def add_decoded_signals(path, dbc_path) -> int:
    """Append the signals of MDF4 bus log ``path`` decoded with ``dbc_path`` to the file; return their count."""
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
