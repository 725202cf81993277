"""The fit's human report: report.md and fit.png of p_ic logged, nominal and fitted."""

from pathlib import Path

import numpy as np

from ecuboost.atomicfile import write_bytes
from ecuboost.fit import drive as driving
from ecuboost.fit import summary


def plot_p_ic(result, path):
    """Write a PNG of p_ic (kPa) over time (s): logged, nominal and fitted."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = result.data
    whole = driving.Drive(data, result.base, driving.record_segments(data), ("p_ic",))
    t = data["t"]
    fig, ax = plt.subplots(figsize=(10, 4))
    ax.plot(t, data["p_ic"], ".", ms=3, color="0.3", label="logged")
    ax.plot(t, whole.simulate(np.zeros_like(result.estimate.z))["p_ic"], label="nominal model")
    ax.plot(t, whole.simulate(result.estimate.z)["p_ic"], label="fitted plant")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("p_ic (kPa)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def write_report(result, directory, sources):
    """Write report.md and fit.png into ``directory`` (created)."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    lines = [f"# Fit of {', '.join(sources)}", "", f"Validation: {result.scheme.describe()}", "", "## Parameters", ""]
    lines += [f"- {summary.parameter_line(row)}" for row in summary.parameter_rows(result)]
    lines += [f"- {line}" for line in summary.correlation_lines(result)]
    lines += ["", "## Outputs", ""] + [f"- {summary.output_line(n, f)}" for n, f in result.figures.items()]
    lines += ["", "## Verdict", ""] + [f"- {line}" for line in result.verdicts] + ["", "![p_ic](fit.png)", ""]
    write_bytes(directory / "report.md", "\n".join(lines).encode())
    plot_p_ic(result, directory / "fit.png")
