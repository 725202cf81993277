"""``ecuboost import LOG -o OUT.csv``: any log as measured-data CSV."""

from ecuboost.atomicfile import check_writable
from ecuboost.cli.logargs import add_log_arguments, input_paths
from ecuboost.logs import read_log
from ecuboost.measured import write_measured


def add_arguments(parser):
    """Declare the options."""
    add_log_arguments(parser, "log")
    parser.add_argument("-o", "--output", required=True, help="schema CSV to write (ecuboost.measured)")


def run(args) -> int:
    """Write the CSV, say what came from where."""
    check_writable(args.output, inputs=input_paths(args))
    data = read_log(args.log, channels=args.channels, record=args.record, dbc=args.dbc, signals=args.signals)
    for warning in data.warnings:
        print(f"warning: {warning}")
    write_measured(args.output, data.columns)
    print(f"wrote {len(data)} rows of {data.source} to {args.output}"
          + (f" ({len(data.records)} records)" if len(data.records) > 1 else ""))
    for name, origin in data.origin.items():
        print(f"  {name:<9} <- {origin}")
    return 0
