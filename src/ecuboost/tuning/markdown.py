"""Markdown table helpers of the tune report."""

import numpy as np


def fmt(value, digits=3):
    """A table cell ('–' for None or NaN)."""
    if value is None or (isinstance(value, float) and not np.isfinite(value)):
        return "–"
    return f"{value:.{digits}g}" if isinstance(value, float) else str(value)


def table(header, rows):
    """A markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(fmt(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def error_grid(rows, errors, speeds_rpm, cell):
    """Rows per FF error, columns per speed (rpm), of ``cell(rows, N, error)``."""
    return [[f"{100 * e:+.0f} %"] + [cell(rows, N, e) for N in speeds_rpm] for e in errors]
