"""``ecuboost ecu --interface socketcan --channel vcan0 --cal CAL.toml``: the controller as a bus peer."""

import argparse
import json

from ecuboost.atomicfile import check_writable
from ecuboost.cli.logargs import input_paths
from ecuboost.can.busconfig import check_free_ids
from ecuboost.hil.peerspec import BusEnd, EcuSpec
from ecuboost.hil.serve import run_ecu
from ecuboost.hil.xcpecu import MASTER_ID, SLAVE_ID
from ecuboost.calibration import load_calibration
from ecuboost.cli import learning
from ecuboost.errors import Interrupted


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


def can_id(text) -> int:
    """Parse an 11-bit CAN ID ('0x700', '1792')."""
    try:
        value = int(text, 0)
    except ValueError:
        value = -1
    if not 0 <= value <= 0x7FF:
        raise argparse.ArgumentTypeError(f"{text!r}: expected an 11-bit CAN ID, 0 ... 0x7FF")
    return value


def add_xcp_ids(parser):
    """Declare the XCP-on-CAN identifiers (default 0x700 master -> slave, 0x701 slave -> master)."""
    parser.add_argument("--xcp-master-id", type=can_id, default=MASTER_ID,
                        help=f"CAN ID of XCP commands to the ECU (default 0x{MASTER_ID:X})")
    parser.add_argument("--xcp-slave-id", type=can_id, default=SLAVE_ID,
                        help=f"CAN ID of the ECU's XCP answers and DAQ (default 0x{SLAVE_ID:X})")


def add_xcp_arguments(parser):
    """Declare --xcp, its CAN IDs and --xcp-cal-out."""
    parser.add_argument("--xcp", action="store_true", help="run an XCP-on-CAN slave in the ECU (calibration, DAQ)")
    add_xcp_ids(parser)
    parser.add_argument("--xcp-cal-out", help="write the calibration as the ECU holds it at the end (after XCP writes)")


def xcp_ids(args, signal_map=None):
    """Return (master, slave) CAN IDs when --xcp is given, else None; refuse IDs ``signal_map``'s DBC uses."""
    ids = (args.xcp_master_id, args.xcp_slave_id) if args.xcp else None
    if signal_map is not None:
        check_free_ids(signal_map.db, ids, signal_map.dbc_path)
    return ids


def add_arguments(parser):
    """Declare the ECU options."""
    add_bus_arguments(parser)
    parser.add_argument("--cal", help="calibration TOML (default: the shipped default calibration)")
    add_xcp_arguments(parser)
    learning.add_arguments(parser)


def _finish_learning(args, cal, learned) -> None:
    """Write the learned table and print where, if the ECU learned."""
    if learned is not None:
        print(learning.finish(args, cal, learned))


def bus_end(args) -> BusEnd:
    """Return the bus and files of a peer command's arguments."""
    return BusEnd(args.interface, args.channel, args.log, args.stats, args.duration, args.dbc, args.signals)


def run(args) -> int:
    """Run the ECU until stopped; print its statistics (and write its learned table)."""
    check_writable(args.log, args.stats, args.xcp_cal_out, args.learned, args.cal_out, inputs=input_paths(args, exclude=("log",)))
    cal = load_calibration(args.cal)
    spec = EcuSpec(bus_end(args), args.cal, xcp_ids(args), args.xcp_cal_out)
    learned = learning.start(args, cal)
    try:
        stats = run_ecu(spec, cal, learned)
    except Interrupted:
        _finish_learning(args, cal, learned)  # a signal is the ECU's normal end: its learned table is still written
        raise
    print(json.dumps(stats, indent=2))
    _finish_learning(args, cal, learned)
    return 0
