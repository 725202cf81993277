"""Strict JSON output: numpy values as plain numbers, non-finite floats as null."""

import json
import math
from pathlib import Path

import numpy as np

from ecuboost.atomicfile import write_text


def plain(value):
    """``value`` with numpy values as Python ones and NaN/inf as None, recursively."""
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [plain(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (np.integer, int)):
        return int(value)
    if isinstance(value, (np.floating, float)):
        return float(value) if math.isfinite(value) else None
    return value


def dumps(value, indent=2) -> str:
    """Strict JSON text of ``value`` with a final newline."""
    return json.dumps(plain(value), indent=indent, allow_nan=False) + "\n"


def write_json(value, path, indent=2) -> Path:
    """Write ``value`` as strict JSON to ``path`` atomically; the path."""
    return write_text(Path(path), dumps(value, indent))
