"""The options every command that reads measured data shares: the log, --channels, --record, --dbc, --signals."""


def add_log_arguments(parser, name, many=False):
    """Declare the log argument ``name`` (one or, ``many``, several) and the --channels, --record, --dbc, --signals options."""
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
