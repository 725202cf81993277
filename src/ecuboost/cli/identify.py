"""``ecuboost identify STEP.csv``: the model of one logged duty step."""

import argparse
import math

from ecuboost.atomicfile import check_writable
from ecuboost.errors import ExperimentRejected
from ecuboost.jsonfile import write_json
from ecuboost.cli.logargs import add_log_arguments, input_paths
from ecuboost.logs import read_log
from ecuboost.measured import MeasuredData
from ecuboost.tuning.identify import Limits, identify_measured, rejected_dict


def _pair(text):
    """'LO:HI' as two finite floats, LO < HI."""
    try:
        lo, hi = (float(v) for v in text.split(":"))
    except ValueError:
        lo = hi = math.nan
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise argparse.ArgumentTypeError(f"{text!r}: expected LO:HI, two numbers with LO < HI")
    return lo, hi


def _window(data, window):
    """Rows with START <= t < END (s), not empty."""
    t = data["t"]
    keep = (t >= window[0]) & (t < window[1])
    if not keep.any():
        raise ExperimentRejected(f"{data.source}: no rows with {window[0]:g} <= t < {window[1]:g} s")
    return MeasuredData({name: column[keep] for name, column in data.columns.items()},
                        f"{data.source} [{window[0]:g}, {window[1]:g}) s")


def add_arguments(parser):
    """Declare the options."""
    add_log_arguments(parser, "step")
    parser.add_argument("--json", dest="json_out", help="write the result as JSON to this file")
    parser.add_argument("--active-region", type=_pair, default=Limits().active_region_pct, metavar="LO:HI",
                        help="duty range (%%) in which the actuator responds; steps leaving it are rejected")
    parser.add_argument("--window", type=_pair, metavar="START:END",
                        help="use only rows with START <= t < END (s), e.g. one step of a longer log")


def run(args) -> int:
    """Print the model or the rejection (exit 1)."""
    check_writable(args.json_out, inputs=input_paths(args))
    data = read_log(args.step, channels=args.channels, record=args.record, required=("t", "wg_dc", "p_ic"),
                    dbc=args.dbc, signals=args.signals)
    for warning in data.warnings:
        print(f"warning: {warning}")
    try:
        if args.window:
            data = _window(data, args.window)
        result = identify_measured(data, Limits(active_region_pct=args.active_region)).to_dict()
    except ExperimentRejected as exc:
        result = rejected_dict(str(exc))
    if args.json_out:
        write_json(result, args.json_out)
    if not result["accepted"]:
        print(f"rejected: {result['reason']}")
        return 1
    for name, unit in (("K", "kPa/%"), ("zeta", ""), ("T", "s"), ("delay_s", "s")):
        lo, hi = result[f"{name}_ci"]
        print(f"{name:8s} {result[name]:10.4g} {unit:6s} 95% [{lo:.4g}, {hi:.4g}]")
    print(f"nrmse    {result['nrmse']:10.4g}")
    thesis = result["thesis"]
    print(f"thesis 3.2.1 (no dead time): K {thesis['K']:.4g} kPa/%, zeta {thesis['zeta']:.4g}, T {thesis['T']:.4g} s")
    return 0
