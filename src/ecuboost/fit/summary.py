"""A fit's parameters with 95 % intervals, its JSON report and its printed lines."""

import math

import numpy as np

from ecuboost.fit import parameters
from ecuboost.fit.estimate import Z95


def parameter_rows(result):
    """One dict per candidate: value, nominal, 95 % interval (candidate's unit), z, std, posterior shares."""
    e = result.estimate
    std = dict(zip(e.selected, e.std()))
    rows = []
    for i, c in enumerate(parameters.CANDIDATES):
        nominal = parameters.nominal_value(result.base, c)
        row = {"name": c.name, "meaning": c.meaning, "unit": c.unit if c.kind == "offset" else "",
               "keys": list(c.keys), "identified": i in e.selected, "nominal": nominal,
               "posterior_share_nominal": float(result.shares_nominal[i]),
               "posterior_share_fit": float(result.shares_fit[i])}
        if i in e.selected:
            s, z = float(std[i]), float(e.z[i])
            lo = c.value(nominal, z - Z95 * s)
            row.update(value=c.value(nominal, z), z=z, z_std=s,
                       interval95=[lo if c.floor is None else max(lo, c.floor), c.value(nominal, z + Z95 * s)])
        else:
            row.update(value=nominal, z=0.0, z_std=None, interval95=None)
        rows.append(row)
    return rows


def report(result, sources):
    """The fit's JSON report."""
    e = result.estimate
    names = [parameters.NAMES[i] for i in e.selected]
    return {
        "records": list(sources), "validation": result.scheme.describe(), "converged": e.converged,
        "message": e.message, "parameters": parameter_rows(result),
        "correlation": {"parameters": names, "matrix": np.round(e.correlation(), 4).tolist()},
        "outputs": result.figures, "verdicts": result.verdicts, "baseline_bands": result.baseline,
        "starts": e.starts, "warnings": result.warnings, "seconds": result.seconds,
        "simulations": result.simulations,
    }


def _shown(value, unit):
    """Value to 4 digits with unit."""
    return f"{value:.4g}{' ' + unit if unit else ''}"


def parameter_line(row):
    """Printed line of a parameter row."""
    if not row["identified"]:
        return (f"{row['name']}: not identified by this record, kept at {_shown(row['nominal'], row['unit'])} "
                f"(posterior/prior spread {row['posterior_share_nominal']:.2f})")
    lo, hi = row["interval95"]
    ratio = "" if row["unit"] else f" (x{math.exp(row['z']):.3f} of nominal)"
    return (f"{row['name']}: {_shown(row['value'], row['unit'])}{ratio}, 95 % interval {lo:.4g} .. {hi:.4g}, "
            f"nominal {_shown(row['nominal'], row['unit'])}")


def output_line(name, figures):
    """Printed line per output: RMS (bias) of each figure."""
    def part(key):
        """'RMS (bias)' of one figure, or '-'."""
        stats = figures.get(key)
        return "-" if not stats or stats["rms"] is None else f"{stats['rms']:.3g} ({stats['bias']:+.3g})"
    text = (f"{name}: RMS (bias) nominal {part('nominal_training')} / held out {part('nominal_heldout')}; fit "
            f"{part('fit_training')} / held out {part('fit_heldout')}")
    if "baseline_heldout" in figures:
        text += f"; black-box baseline {part('baseline_training')} / held out {part('baseline_heldout')}"
    return text


def correlation_lines(result, threshold=0.8):
    """Fitted pairs correlating beyond ``threshold``."""
    e = result.estimate
    corr = e.correlation()
    names = [parameters.NAMES[i] for i in e.selected]
    return [f"correlated: {names[a]} and {names[b]} ({corr[a, b]:+.2f})" for a in range(len(names))
            for b in range(a + 1, len(names)) if abs(corr[a, b]) >= threshold]
