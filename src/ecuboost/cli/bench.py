"""``ecuboost bench --scenario SCEN.toml [--cal CAL.toml] --interface … --channel … -o RUN/ [--learned FILE]
[--cal-out CAL.toml]``."""

from ecuboost.atomicfile import check_writable
from ecuboost.cli.logargs import input_paths
from ecuboost.calibration import load_calibration
from ecuboost.cli import learning
from ecuboost.cli.ecu import add_dbc_arguments, add_xcp_arguments, xcp_ids
from ecuboost.hil.bench import LOG_FORMATS, run_bench
from ecuboost.hil.metrics import metrics_table
from ecuboost.hil.scenario import load_bench_setup


def add_run_arguments(parser):
    """Declare the options bench and demo share: calibration, plant model, log format."""
    parser.add_argument("--cal", help="calibration TOML (default: the shipped default calibration)")
    parser.add_argument("--model", help="plant model TOML with parameter overrides")
    parser.add_argument("--log-format", choices=LOG_FORMATS, default="blf",
                        help="bus log format (default blf; mf4: MDF4 bus log plus the decoded signals)")


def add_arguments(parser):
    """Declare the bench options."""
    parser.add_argument("--scenario", required=True, help="scenario TOML (reference steps, speed changes)")
    add_run_arguments(parser)
    parser.add_argument("--interface", default="virtual",
                        help="virtual (default: all peers in this process, deterministic) or socketcan "
                             "(plant and ECU as separate processes)")
    parser.add_argument("--channel", help="bus channel (socketcan default vcan0)")
    parser.add_argument("-o", "--out", required=True, help="output directory RUN/")
    add_dbc_arguments(parser)
    add_xcp_arguments(parser)
    learning.add_arguments(parser)


def print_run(metrics, out) -> None:
    """Print where the run went and its metrics table."""
    print(f"bus: {metrics['interface']} ({metrics['channel']}, {metrics['mode']})")
    print(f"wrote {out}/: {metrics['log']}, run.csv, metrics.json, run.png")
    print(metrics_table(metrics))


def run(args) -> int:
    """Run the bench and print its metrics."""
    check_writable(args.learned, args.cal_out, args.xcp_cal_out, directories=[args.out], inputs=input_paths(args))
    setup = load_bench_setup(args.scenario, args.cal, args.model, args.dbc, args.signals)
    ids = xcp_ids(args, setup.signal_map())  # a bad DBC, map or XCP ID stops here, before any peer starts
    channel = args.channel or ("vcan0" if args.interface == "socketcan" else None)
    cal = load_calibration(setup.cal_path)
    learned = learning.start(args, cal)
    metrics = run_bench(setup, args.out, interface=args.interface, channel=channel, log_format=args.log_format,
                        xcp_ids=ids, cal_out=args.xcp_cal_out, learned=learned, cal=cal)
    print_run(metrics, args.out)
    if learned is not None:
        print(learning.finish(args, cal, learned))
    return 0
