"""``ecuboost a2l --cal CAL.toml -o ECU.a2l``: the ECU peer's A2L."""

from ecuboost.atomicfile import check_writable
from ecuboost.cli.logargs import input_paths
from ecuboost.calibration import load_calibration
from ecuboost.cli.ecu import add_xcp_ids
from ecuboost.hil.a2l import a2l_text
from ecuboost.atomicfile import write_bytes


def add_arguments(parser):
    """Declare the options."""
    parser.add_argument("--cal", help="calibration TOML (default: the shipped default calibration)")
    parser.add_argument("-o", "--out", required=True, help="A2L file to write")
    add_xcp_ids(parser)


def run(args) -> int:
    """Write the A2L, count its entries."""
    check_writable(args.out, inputs=input_paths(args))
    text = a2l_text(load_calibration(args.cal), args.xcp_master_id, args.xcp_slave_id)
    write_bytes(args.out, text.encode("latin-1"))
    print(f"wrote {args.out}: {text.count('/begin CHARACTERISTIC')} characteristics, "
          f"{text.count('/begin AXIS_PTS')} axes, {text.count('/begin MEASUREMENT')} measurements, "
          f"XCP on CAN 0x{args.xcp_master_id:X}/0x{args.xcp_slave_id:X}")
    return 0
