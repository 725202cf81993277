"""Input paths checked before opening: a FIFO, device or socket would block or never end."""

import os
import stat

KINDS = ((stat.S_ISFIFO, "a FIFO (named pipe)"), (stat.S_ISCHR, "a character device"),
         (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket"))


def check_regular(path, error) -> None:
    """``error`` naming ``path`` if it exists and is neither a regular file nor a directory."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return  # missing or unreadable: the reader's own open says which
    for test, kind in KINDS:
        if test(mode):
            raise error(f"{path}: is {kind}, not a regular file; ecuboost reads files only")
