"""MHD and bootmod3 CSV logs (BMW): ``#`` preamble kept as info, then a delimited table."""

from ecuboost.logs.delimited import find_layout, read_table, text_lines

PREAMBLE = "#"


def preamble(lines):
    """The ``#key: value`` (or ``#key,value``) lines at the top as a dict."""
    info = {}
    for line in lines:
        if not line.startswith(PREAMBLE):
            break
        body = line[len(PREAMBLE):].strip()
        key, sep, value = body.partition(":") if ":" in body else body.partition(",")
        info[key.strip()] = value.strip().strip(",").strip() if sep else ""
    return info


def read_mhd(path, data):
    """RawLog of MHD/bootmod3 CSV bytes ``data``."""
    lines, ends = text_lines(path, data)
    raw = read_table(path, lines, find_layout(path, lines), "mhd", "MHD/bootmod3 CSV", open_end=not ends)
    raw.info = preamble(lines)
    return raw
