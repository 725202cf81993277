"""``ecuboost replay LOG --cal CAL.toml -o OUT.csv``: the tick over logged inputs."""

import numpy as np

from ecuboost.atomicfile import check_writable
from ecuboost.calibration import load_calibration
from ecuboost.cli import learning
from ecuboost.cli.logargs import add_log_arguments, input_paths
from ecuboost.replay import replay_file


def add_arguments(parser):
    """Declare the options."""
    add_log_arguments(parser, "input")
    parser.add_argument("--cal", help="calibration TOML (default: the shipped default calibration)")
    parser.add_argument("-o", "--output", required=True, help="output CSV: inputs plus wg_dc and the terms")
    learning.add_arguments(parser)


def run(args) -> int:
    """Replay and print a summary line."""
    check_writable(args.output, args.learned, args.cal_out, inputs=input_paths(args))
    cal = load_calibration(args.cal)
    learned = learning.start(args, cal)
    columns = replay_file(cal, args.input, args.output, learned, channels=args.channels, record=args.record,
                          dbc=args.dbc, signals=args.signals)
    n = len(columns["t"])
    faults = int(np.count_nonzero(columns["fault"]))
    saturated = int(np.count_nonzero(columns["sat"]))
    print(f"replayed {n} ticks to {args.output}: {faults} in fail-safe, {saturated} saturated")
    if learned is not None:
        print(learning.finish(args, cal, learned))
    return 0
