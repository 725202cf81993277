"""Counts of the hidden-effect tests per generator, record length and effect, printed at the end of the session."""

import math

LENGTH_BANDS_S = (5.0, 18.0, 60.0, 120.0, math.inf)
"""Record length bands (s): 5-18 s are cross-validated, 18 s and more judged by the time split."""
COUNTS = {}
"""(generator, band) -> {'records': n, 'clean': n, 'effects': {effect: [hidden, detected, false positives]}}."""


def band(duration_s):
    """Label of the LENGTH_BANDS_S band holding duration_s (s)."""
    for lo, hi in zip(LENGTH_BANDS_S[:-1], LENGTH_BANDS_S[1:]):
        if duration_s < hi:
            return f"{lo:g}-{hi:g} s" if math.isfinite(hi) else f">= {lo:g} s"
    return f">= {LENGTH_BANDS_S[-2]:g} s"


def add(generator, duration_s, hidden, detected, false_positives):
    """Count one record: its hidden effect names, those detected, the supported effects that were not hidden."""
    entry = COUNTS.setdefault((generator, band(duration_s)), {"records": 0, "clean": 0, "effects": {}})
    entry["records"] += 1
    entry["clean"] += not hidden
    for name in set(hidden) | set(false_positives):
        row = entry["effects"].setdefault(name, [0, 0, 0])
        row[0] += name in hidden
        row[1] += name in detected
        row[2] += name in false_positives


def table():
    """Lines of the rates table (empty when no hidden-effect test ran)."""
    if not COUNTS:
        return []
    lines = [f"{'generator':18s} {'length':10s} {'records':>7s} {'clean':>5s}  {'effect':22s} {'detected':>16s} "
             f"{'false positives':>15s}"]
    for (generator, length), entry in sorted(COUNTS.items()):
        rows = sorted(entry["effects"].items()) or [("(none supported)", [0, 0, 0])]
        for name, (hidden, detected, false_pos) in rows:
            rate = f"{detected}/{hidden} = {detected / hidden:.0%}" if hidden else "-"
            lines.append(f"{generator:18s} {length:10s} {entry['records']:7d} {entry['clean']:5d}  {name:22s} "
                         f"{rate:>16s} {false_pos:>7d}/{entry['records']:<7d}")
    hidden = sum(r[0] for e in COUNTS.values() for r in e["effects"].values())
    detected = sum(r[1] for e in COUNTS.values() for r in e["effects"].values())
    false_pos = sum(r[2] for e in COUNTS.values() for r in e["effects"].values())
    records = sum(e["records"] for e in COUNTS.values())
    lines.append(f"all: {records} records, detected {detected}/{hidden}"
                 + (f" = {detected / hidden:.1%}" if hidden else "") + f", {false_pos} false positives")
    return lines


def export():
    """COUNTS as [generator, band, entry] rows a test worker hands to the controlling process."""
    return [[generator, length, entry] for (generator, length), entry in COUNTS.items()]


def merge(rows):
    """Add a worker's exported rows to COUNTS."""
    for generator, length, entry in rows:
        mine = COUNTS.setdefault((generator, length), {"records": 0, "clean": 0, "effects": {}})
        mine["records"] += entry["records"]
        mine["clean"] += entry["clean"]
        for name, counts in entry["effects"].items():
            row = mine["effects"].setdefault(name, [0, 0, 0])
            row[:] = [a + b for a, b in zip(row, counts)]
