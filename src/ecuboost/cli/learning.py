"""The learned-feedforward options --learned FILE (start from, write back) and --cal-out CAL (table folded in)."""

from ecuboost.calibration import write_calibration
from ecuboost.controller import folded, start_table, write_learned, zero_table
from ecuboost.errors import CalibrationError


def add_arguments(parser):
    """Declare --learned and --cal-out."""
    parser.add_argument("--learned", metavar="FILE",
                        help="learned feedforward correction: start from FILE (empty if it does not exist yet) "
                             "and write the final table back to it")
    parser.add_argument("--cal-out", metavar="CAL.toml",
                        help="write the calibration with the learned correction folded into its feedforward map")


def start(args, cal):
    """Learned table (%) to start from, or None; raise if the calibration does not adapt."""
    if not (args.learned or args.cal_out):
        return None
    if not cal.adapt_enabled:
        raise CalibrationError(f"{cal.source}: feedforward_adaptation.enabled: must be true for --learned / --cal-out")
    return start_table(args.learned, cal) if args.learned else zero_table(cal)


def finish(args, cal, table) -> str:
    """Write ``table`` (%) to --learned and --cal-out; a summary line."""
    if table is None:
        return ""
    written = [f"{write_learned(args.learned, cal, table)}"] if args.learned else []
    if args.cal_out:
        written.append(f"{write_calibration(folded(cal, table), args.cal_out)} (folded into the map)")
    return f"learned feedforward correction {table.min():+.2f} .. {table.max():+.2f} %: wrote {', '.join(written)}"
