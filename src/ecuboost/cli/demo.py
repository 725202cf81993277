"""``ecuboost demo``: the HIL bench with the shipped demo scenario and calibration; prints its metrics.

Uses SocketCAN vcan0 (plant and ECU as processes) when the host has it, else the embedded virtual bus.
"""

from ecuboost.atomicfile import check_writable
from ecuboost.hil.bench import run_bench
from ecuboost.hil.scenario import load_bench_setup, scenario_path, vcan0_present
from ecuboost.cli.bench import add_run_arguments, print_run


def add_arguments(parser):
    """Declare the demo options."""
    parser.add_argument("-o", "--out", default="runs/demo", help="output directory (default runs/demo)")
    parser.add_argument("--scenario", help="scenario TOML (default: the shipped demo scenario)")
    add_run_arguments(parser)


def run(args) -> int:
    """Run the demo bench on vcan0 if present, else on the virtual bus; print the metrics table."""
    check_writable(directories=[args.out])
    setup = load_bench_setup(args.scenario or scenario_path("demo"), args.cal, args.model)
    interface, channel = ("socketcan", "vcan0") if vcan0_present() else ("virtual", None)
    if interface == "virtual":
        print("no vcan0 on this host: running the embedded default (both peers in one process, virtual bus)")
    metrics = run_bench(setup, args.out, interface=interface, channel=channel, log_format=args.log_format)
    print_run(metrics, args.out)
    return 0
