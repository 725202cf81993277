"""Options of the commands reading measured data; their input files."""

INPUT_OPTIONS = ("log", "input", "step", "data", "heldout", "channels", "dbc", "signals", "cal", "scenario", "model",
                 "base")
"""Argument names that hold input files (one path or a list); ``learned`` is read and written, so not among them."""


def input_paths(args, exclude=()) -> list:
    """Input files of ``args`` but ``exclude`` (a peer's ``--log`` is its output)."""
    paths = []
    for name in (n for n in INPUT_OPTIONS if n not in exclude):
        value = getattr(args, name, None)
        paths += value if isinstance(value, list) else [value] if isinstance(value, str) else []
    return paths



def add_log_arguments(parser, name, many=False):
    """Declare log argument ``name`` (``many``: several) and the map options."""
    parser.add_argument(name, nargs="+" if many else None,
                        help="measured data: any log ecuboost reads (schema CSV, MHD/bootmod3 CSV, delimited text, "
                             ".mlg, .msl, MDF 3/4, .mat, .blf/.asc/.mf4); format from the content")
    parser.add_argument("--channels", metavar="MAP.toml",
                        help="channel map: which log channel is which schema column, in which unit "
                             "(default: the built-in map chosen from the content)")
    parser.add_argument("--record", type=int, metavar="K",
                        help="use only record K (1-based) of a log that pauses over 1 s between pulls")
    parser.add_argument("--dbc", help="DBC of a bus log's frames (.blf/.asc/.mf4; default: the shipped ecuboost.dbc)")
    parser.add_argument("--signals", metavar="MAP.toml",
                        help="signal map naming the quantities in --dbc's messages (goes with --dbc)")
