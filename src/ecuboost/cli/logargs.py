"""The options every command that reads measured data shares: the log, --channels, --record, --dbc."""


def add_log_arguments(parser, name):
    """Declare the log argument ``name`` and the --channels, --record and --dbc options that say how to read it."""
    parser.add_argument(name, help="measured data: any log ecuboost reads (schema CSV, MHD/bootmod3 CSV, delimited "
                                   "text, .mlg, .msl, MDF 3/4, .mat, .blf/.asc); format from the content")
    parser.add_argument("--channels", metavar="MAP.toml",
                        help="channel map: which log channel is which schema column, in which unit "
                             "(default: the built-in map chosen from the content)")
    parser.add_argument("--record", type=int, metavar="K",
                        help="use only record K (1-based) of a log that pauses over 1 s between pulls")
    parser.add_argument("--dbc", help="DBC that decodes a .blf/.asc log's frames (default: the shipped DBC)")
