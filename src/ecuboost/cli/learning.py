"""The options of every command that runs the controller for its learned feedforward correction.

``--learned FILE`` starts the controller from the table saved in FILE (an empty table when FILE
does not exist yet: an ECU's first run) and writes the final table back to it; ``--cal-out CAL``
writes the calibration with the final table folded into its feedforward map. Both need
``[feedforward_adaptation] enabled = true`` in the calibration.
"""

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
    """Return the learned table (%) to start from, or None without --learned / --cal-out; raise if cal does not adapt."""
    if not (args.learned or args.cal_out):
        return None
    if not cal.adapt_enabled:
        raise CalibrationError(f"{cal.source}: feedforward_adaptation.enabled: must be true for --learned / --cal-out")
    return start_table(args.learned, cal) if args.learned else zero_table(cal)


def finish(args, cal, table) -> str:
    """Write the final ``table`` (%) to --learned and the folded calibration to --cal-out; return a summary line."""
    if table is None:
        return ""
    written = [f"{write_learned(args.learned, cal, table)}"] if args.learned else []
    if args.cal_out:
        written.append(f"{write_calibration(folded(cal, table), args.cal_out)} (folded into the map)")
    return f"learned feedforward correction {table.min():+.2f} .. {table.max():+.2f} %: wrote {', '.join(written)}"
