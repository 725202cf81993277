"""``ecuboost fit LOG... -o MODEL.toml``: fit the plant to your engine."""

import os

# the fit is sequential simulation work on one core; BLAS threads only contend with it (set before numpy loads)
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from ecuboost.analysis import loading  # noqa: E402
from ecuboost.atomicfile import check_writable  # noqa: E402
from ecuboost.cli.logargs import add_log_arguments  # noqa: E402
from ecuboost.errors import EcuboostError  # noqa: E402
from ecuboost.jsonfile import write_json  # noqa: E402
from ecuboost.plant import load_plant_parameters  # noqa: E402


def add_arguments(parser):
    """Declare the options."""
    add_log_arguments(parser, "data", many=True)
    parser.add_argument("--heldout", nargs="+", default=[], metavar="LOG",
                        help="records the fit is judged on instead of held-out parts of the training records")
    parser.add_argument("--model", metavar="START.toml",
                        help="model TOML the fit starts from and regularises toward (default: the shipped plant)")
    parser.add_argument("-o", "--output", required=True, metavar="MODEL.toml",
                        help="write the fitted plant here (a model file for sim, analyze, plant, bench, tune --model)")
    parser.add_argument("--json", metavar="FIT.json", help="write the fit's figures as JSON here")
    parser.add_argument("--report", metavar="DIR", help="write report.md and a plot of p_ic into this directory")
    parser.add_argument("--force", action="store_true",
                        help="write the model file even when the fit did not converge")


def run(args) -> int:
    """Fit, print, write the outputs."""
    from ecuboost.fit import modelfile, summary
    from ecuboost.fit.pipeline import fit_records

    check_writable(args.output, args.json, directories=[args.report])
    base = load_plant_parameters(args.model)

    def load(path):
        """One record as the options say."""
        return loading.load(path, dbc=args.dbc, channels=args.channels, record=args.record, signals=args.signals)

    data = loading.combine([load(path) for path in args.data], [load(path) for path in args.heldout])
    result = fit_records(data, base)
    for warning in data.warnings + result.warnings:
        print(f"warning: {warning}")
    print(f"validation: {result.scheme.describe()}")
    rows = summary.parameter_rows(result)
    for row in rows:
        print(summary.parameter_line(row))
    for line in summary.correlation_lines(result):
        print(line)
    for name, figures in result.figures.items():
        print(summary.output_line(name, figures))
    for line in result.verdicts:
        print(line)
    print(f"fit: {result.simulations} simulations in {result.seconds:.1f} s")
    sources = [str(p) for p in args.data]
    if args.json:
        write_json(summary.report(result, sources), args.json)
    if args.report:
        from ecuboost.fit.plot import write_report

        write_report(result, args.report, sources)
    if not result.estimate.converged:
        best = ", ".join(f"{r['name']} = {r['value']:.4g}" for r in rows if r["identified"])
        if not args.force:
            raise EcuboostError(f"fit did not converge ({result.estimate.message}); best point reached: {best}; "
                                f"no model written (--force writes it)")
        print(f"warning: fit did not converge ({result.estimate.message}); writing the best point: {best}")
    modelfile.write_model(result, args.output, sources, args.model)
    print(f"model: {args.output}")
    return 0
