"""``ecuboost ecu --interface socketcan --channel vcan0 --cal CAL.toml``: the controller as a bus peer."""

import json

from ecuboost.hil.serve import serve_ecu
from ecuboost.hil.signals import bus_map
from ecuboost.calibration import load_calibration


def add_bus_arguments(parser, default_interface="socketcan"):
    """Declare the options every bus peer shares: interface, channel, log, stats, duration."""
    parser.add_argument("--interface", default=default_interface,
                        help=f"python-can interface (default {default_interface}; udp_multicast is refused)")
    parser.add_argument("--channel", default="vcan0", help="bus channel (default vcan0)")
    parser.add_argument("--log", help="log every frame this peer sends and receives (.asc or .blf)")
    parser.add_argument("--stats", help="write this peer's statistics as JSON on exit")
    parser.add_argument("--duration", type=float, help="stop after this many seconds (default: at SIGINT/SIGTERM)")
    add_dbc_arguments(parser)


def add_dbc_arguments(parser):
    """Declare --dbc / --signals: a foreign bus contract and its signal map (default: the shipped ecuboost.dbc)."""
    parser.add_argument("--dbc", help="the DBC of the bus (default: the shipped ecuboost.dbc); needs --signals")
    parser.add_argument("--signals", help="signal map TOML placing each quantity in a Message.Signal of --dbc")


def add_arguments(parser):
    """Declare the ECU options."""
    add_bus_arguments(parser)
    parser.add_argument("--cal", help="calibration TOML (default: the shipped default calibration)")


def run(args) -> int:
    """Run the ECU until stopped; print its statistics."""
    cal, signal_map = load_calibration(args.cal), bus_map(args.dbc, args.signals)
    stats = serve_ecu(cal, signal_map, args.interface, args.channel, args.log, args.stats, args.duration)
    print(json.dumps(stats, indent=2))
    return 0
