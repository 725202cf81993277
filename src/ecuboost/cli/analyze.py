"""``ecuboost analyze DATA.csv|LOG.blf|LOG.asc|LOG.mf4``: find where the simulation disagrees with data, and why."""

import os

# the analysis is vector work on one core; BLAS threads only contend with it (set before numpy loads)
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from ecuboost.analysis import extend, loading, report  # noqa: E402
from ecuboost.jsonfile import write_json  # noqa: E402
from ecuboost.plant import load_plant_parameters  # noqa: E402


def add_arguments(parser):
    """Register the analyze options."""
    parser.add_argument("data", help="measured data: CSV (schema of ecuboost.measured) or a .blf/.asc/.mf4 CAN bus log")
    parser.add_argument("--dbc", help="DBC that decodes the log's frames (default: the shipped ecuboost.dbc)")
    parser.add_argument("--json", help="write the report as JSON here")
    parser.add_argument("--report", help="write report.md and PNG plots into this directory")
    parser.add_argument("--model", help="model TOML the analysis starts from (plant-file overrides; default: the shipped plant)")
    parser.add_argument("--model-out", help="write the extended model here (TOML for 'ecuboost sim --model')")


def run(args) -> int:
    """Load, analyse, print the supported effects, write the requested outputs."""
    data = loading.load(args.data, dbc=args.dbc)
    for warning in data.warnings:
        print(f"warning: {warning}")
    if data.frames:
        print(f"frames: {data.frames['decoded']} decoded, {data.frames['unknown_id']} with unknown IDs ignored, "
              f"{data.frames['undecodable']} undecodable")
    analysis = extend.analyse(data, load_plant_parameters(args.model) if args.model else None)
    rep = report.build_report(analysis, data)
    for name, info in rep["coverage"].items():
        if isinstance(info, dict) and info.get("checked") is False:
            print(f"not checked: {name}: {info.get('missing_columns') or info.get('reason')}")
    supported = [e for e in rep["effects"] if e["supported"]]
    for e in supported:
        h = e["gain"]["heldout"]
        print(f"{e['name']} on {e['signal']}: {e['parameters']} (confidence {e['confidence']:.3f}, "
              f"held-out MSE {h['before']:.4g} -> {h['after']:.4g})")
    if not supported:
        print("no effect supported: the nominal model explains the data")
    for u in rep["unexplained"]:
        print(f"unexplained: {u['signal']} residual not white, dominant {u['dominant_hz']:.3g} Hz, "
              f"most correlated with {u['most_correlated']}")
    if args.json:
        write_json(rep, args.json)
    if args.report:
        report.write_human(analysis, rep, args.report)
    if args.model_out:
        report.write_model(analysis, args.model_out)
    return 0
