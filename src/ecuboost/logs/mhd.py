"""MHD and bootmod3 CSV logs (BMW ECUs): a ``#`` preamble, then a names row with units in parentheses.

The preamble (``#Encoding``, ``#Ecu PRGID``, ``#VIN``, …) is kept as the log's info. The table is
a delimited text table (``ecuboost.logs.delimited``): ``Boost (Bar)`` is channel ``Boost (Bar)``
with unit ``Bar``, also found as ``Boost``. Boost and its target are gauge pressures in bar and a
target of 0 means "no target"; the built-in map ``mhd`` says so.
"""

from ecuboost.logs.delimited import find_layout, read_table, text_lines

PREAMBLE = "#"


def preamble(lines):
    """Return the ``#key: value`` (or ``#key,value``) lines at the top of ``lines`` as a dict."""
    info = {}
    for line in lines:
        if not line.startswith(PREAMBLE):
            break
        body = line[len(PREAMBLE):].strip()
        key, sep, value = body.partition(":") if ":" in body else body.partition(",")
        info[key.strip()] = value.strip().strip(",").strip() if sep else ""
    return info


def read_mhd(path, data):
    """Read an MHD/bootmod3 CSV log from its bytes ``data`` into a RawLog."""
    lines, ends = text_lines(path, data)
    raw = read_table(path, lines, find_layout(path, lines), "mhd", "MHD/bootmod3 CSV", open_end=not ends)
    raw.info = preamble(lines)
    return raw
