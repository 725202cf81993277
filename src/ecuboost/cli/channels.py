"""``ecuboost channels LOG``: a log's channels, records and a starter map."""

import math

from ecuboost.errors import EcuboostError
from ecuboost.logs import channelmap, choose_map, read_raw, survey


def add_arguments(parser):
    """Declare the options."""
    parser.add_argument("log", help="any log ecuboost reads; format from the content")
    parser.add_argument("--channels", metavar="MAP.toml", help="channel map to check against the log "
                                                              "(default: the built-in map chosen from the content)")
    parser.add_argument("--dbc", help="DBC of a bus log's frames (.blf/.asc/.mf4; default: the shipped ecuboost.dbc)")
    parser.add_argument("--signals", metavar="MAP.toml", help="signal map of --dbc's messages (goes with --dbc)")


def _number(value):
    """Float as a table cell ('-' if NaN)."""
    return "-" if math.isnan(value) else f"{value:.6g}"


def run(args) -> int:
    """Print channels, records, starter map."""
    raw = read_raw(args.log, args.dbc, args.signals)
    summaries = survey.channels(raw)
    print(f"{raw.path}: {raw.format}, {len(summaries)} channels")
    for key, value in raw.info.items():
        print(f"  {key}: {value}")
    for note in raw.notes:
        print(f"warning: {note}")
    width = max(len(s.name) for s in summaries)
    print(f"\n{'channel':<{width}}  {'unit':<8} {'samples':>8} {'rate Hz':>8} {'min':>12} {'max':>12}")
    for s in summaries:
        print(f"{s.name:<{width}}  {s.unit or '-':<8} {s.samples:>8} {_number(s.rate_hz):>8} "
              f"{_number(s.low):>12} {_number(s.high):>12}")
    try:
        cmap = channelmap.load(args.channels) if args.channels else choose_map(raw)
    except EcuboostError as exc:
        if args.channels:
            raise
        cmap = None
        print(f"\nno built-in channel map: {exc}")
    records = survey.records(raw, cmap) if cmap is not None else ()
    if records:
        print("\nrecords (pauses over 1 s split the log; choose one with --record K):")
        for k, (start, stop, t_start, t_end) in enumerate(records, start=1):
            print(f"  {k}: rows {start + 1}-{stop}, t {t_start:.6g} .. {t_end:.6g} s ({t_end - t_start:.4g} s)")
    if cmap is not None:
        print(f"\nchannel map: {cmap.source}")
    print("\n# starter channel map: check every line, then pass it with --channels MAP.toml")
    try:
        print(survey.starter_map(raw, cmap), end="")
    except EcuboostError as exc:
        print(f"# {exc}\n" + survey.starter_map(raw), end="")
    return 0
