"""An XCP master's DOWNLOAD that repeats a command the slave answered ERR_CMD_BUSY (its write budget of the tick spent)."""

import time

from pyxcp.types import XcpResponseError

BUSY_REPEATS = 2000
"""How often a busy DOWNLOAD is repeated before the error stands (each after a 1 ms pause: 2 s in all)."""


def download(x, data):
    """DOWNLOAD ``data`` with pyxcp master ``x``, repeated while the slave answers ERR_CMD_BUSY (the MTA did not move)."""
    for _ in range(BUSY_REPEATS):
        try:
            return x.download(data)
        except XcpResponseError as exc:
            if "ERR_CMD_BUSY" not in str(exc.get_error_code()):
                raise
            time.sleep(0.001)
    return x.download(data)
