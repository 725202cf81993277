"""``ecuboost analyze LOG... [--heldout LOG...] [--channels MAP.toml] [--record K]``: find where the simulation disagrees with data, and why."""

import os

# the analysis is vector work on one core; BLAS threads only contend with it (set before numpy loads)
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from ecuboost.atomicfile import check_writable  # noqa: E402
from ecuboost.analysis import extend, loading, report  # noqa: E402
from ecuboost.calibration import load_calibration, write_calibration  # noqa: E402
from ecuboost.cli.logargs import add_log_arguments, input_paths  # noqa: E402
from ecuboost.errors import DataFormatError  # noqa: E402
from ecuboost.jsonfile import write_json  # noqa: E402
from ecuboost.plant import load_plant_parameters  # noqa: E402


def add_arguments(parser):
    """Register the analyze options."""
    add_log_arguments(parser, "data", many=True)
    parser.add_argument("--heldout", nargs="+", default=[], metavar="LOG",
                        help="records the model is judged on instead of held-out parts of the training records")
    parser.add_argument("--json", help="write the report as JSON here")
    parser.add_argument("--report", help="write report.md and PNG plots into this directory")
    parser.add_argument("--model", help="model TOML the analysis starts from (plant-file overrides; default: the shipped plant)")
    parser.add_argument("--model-out", help="write the extended model here (TOML for 'ecuboost sim --model')")
    parser.add_argument("--cal", help="the calibration the logged ECU ran (feedforward axes, duty limits); default: 250 rpm x "
                                      "10 kPa cells, 0..100 %% duty")
    parser.add_argument("--cal-out", help="write --cal with the supported feedforward corrections here")


def run(args) -> int:
    """Load, analyse, print the supported effects, write the requested outputs."""
    check_writable(args.json, args.model_out, args.cal_out, directories=[args.report], inputs=input_paths(args))
    if args.cal_out and not args.cal:
        raise DataFormatError("--cal-out: needs --cal, the calibration the logged ECU ran")
    calibration = load_calibration(args.cal) if args.cal else None

    def load(path):
        """One record, read as the options say."""
        return loading.load(path, dbc=args.dbc, channels=args.channels, record=args.record, signals=args.signals)

    data = loading.combine([load(path) for path in args.data], [load(path) for path in args.heldout])
    for warning in data.warnings:
        print(f"warning: {warning}")
    if data.frames:
        print("frames: " + ", ".join(f"{count} {what}" for what, count in data.frames.items()))
    analysis = extend.analyse(data, load_plant_parameters(args.model) if args.model else None, calibration,
                              for_report=True)
    corrected = report.corrected_calibration(analysis, data) if args.cal_out else None
    rep = report.build_report(analysis, data)
    print(f"validation: {rep['validation']}")
    for name, info in rep["coverage"].items():
        if isinstance(info, dict) and info.get("checked") is False:
            print(f"not checked: {name}: missing {', '.join(info['missing_columns'])}")
    for n in rep["nominal_errors"]:
        print(f"nominal model on {report.nominal_line(n)}")
    supported = [e for e in rep["effects"] if e["supported"]]
    for e in supported:
        h = e["gain"]["heldout"]
        shown = "bins below" if report.per_node(e) else e["parameters"]
        print(f"{e['name']} on {e['signal']}: {shown} (confidence {e['confidence']:.3f}, "
              f"held-out MSE {h['before']:.4g} -> {h['after']:.4g})")
    if not supported:
        print("no effect supported: the nominal model explains the data")
    for line in report.feedforward_path_lines(rep):
        print(line)
    for N, p_ref, c, ci, seconds, note in report.feedforward_table(rep):
        print(f"feedforward at {N:.0f} rpm, {p_ref:.0f} kPa: {c:+.2f} ± {ci:.2f} % duty ({seconds:.1f} s): {note}")
    for m in rep[report.MODEL_STRUCTURE]:
        print(f"{report.MODEL_STRUCTURE}: {report.structure_line(m, rep['effects'])}")
    for u in rep["unexplained"]:
        print(f"unexplained: {u['signal']} residual not white, dominant {u['dominant_hz']:.3g} Hz, "
              f"most correlated with {u['most_correlated']}")
    if args.json:
        write_json(rep, args.json)
    if args.report:
        report.write_human(analysis, rep, args.report)
    if args.model_out:
        report.write_model(analysis, args.model_out)
    if args.cal_out:
        write_calibration(corrected, args.cal_out)
    return 0
