"""MegaLogViewer text logs (``.msl``): titles, names row, units row, data; ``MARK`` lines kept."""

from ecuboost.logs.delimited import find_layout, read_table, text_lines

MARKER = "MARK"


def read_msl(path, data):
    """RawLog of ``.msl`` bytes ``data``."""
    lines, ends = text_lines(path, data)
    layout = find_layout(path, lines)
    raw = read_table(path, lines, layout, "msl", "MegaLogViewer text (.msl)",
                     skip_line=lambda line: line.startswith(MARKER), open_end=not ends)
    rows = 0
    for line in lines[layout.first_data_line:]:
        if line.startswith(MARKER):
            raw.markers.append((rows, line.strip()))
        elif line.strip():
            rows += 1
    raw.info = {"title": " / ".join(line.strip().strip('"') for line in lines[:layout.names_line] if line.strip())}
    return raw
