"""Input paths checked before they are opened: a FIFO, device or socket is refused, never read.

Opening a FIFO blocks until something writes to it, and a device can read forever; every reader
of input files (logs, bus logs, TOML, the schema CSV) asks :func:`check_regular` first.
"""

import os
import stat

KINDS = ((stat.S_ISFIFO, "a FIFO (named pipe)"), (stat.S_ISCHR, "a character device"),
         (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket"))


def check_regular(path, error) -> None:
    """Raise ``error`` (an EcuboostError class) naming ``path`` if it exists and is neither a regular file nor a directory."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return  # missing or unreadable: the reader's own open says which
    for test, kind in KINDS:
        if test(mode):
            raise error(f"{path}: is {kind}, not a regular file; ecuboost reads files only")
