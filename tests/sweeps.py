"""Seeded detection sweeps as one test per seed, the sweep's detection and false-positive rates judged once.

A seed test records its outcome (``Seed.record``, a test property that pytest-xdist carries to the controlling
process); ``collect`` adds the outcomes up there, ``judge`` gives each complete sweep's verdict at the end of the
session. An ``xfail(strict=True)`` mark on a sweep's tests applies to the sweep's rates, not to each seed.
"""

import pytest

MIN_DETECTION = 0.95
"""Least share of hidden effects detected, and 1 - the largest share of false positives per record with effects."""
EXPECTED_MISS = pytest.StashKey()
"""Stash key of a seed test: (reason, strict) of its sweep's known miss."""
PROPERTY = "sweep"
SWEEPS = {}
"""Sweep name -> totals of the seeds recorded so far (controlling process)."""


def seeds(effect_seeds, clean_seeds):
    """Decorator: parametrize a test as one sweep, a case per seed with effects (id effect-S) and per clean seed."""
    cases = ([pytest.param(s, None, id=f"effect-{s}") for s in effect_seeds]
             + [pytest.param(s, 0, id=f"clean-{s}") for s in clean_seeds])

    def decorate(test):
        return pytest.mark.parametrize("seed, n_effects", cases)(pytest.mark.sweep(len(cases))(test))
    return decorate


def is_seed_test(item) -> bool:
    """Whether ``item`` is one seed of a sweep (parametrized by ``seeds``)."""
    return item.get_closest_marker("sweep") is not None


def move_expected_miss(item):
    """Take a seed test's xfail mark off the seed and keep it for its sweep's verdict."""
    marks = [m for m in item.own_markers if m.name == "xfail"]
    if marks:
        item.own_markers[:] = [m for m in item.own_markers if m.name != "xfail"]
        item.stash[EXPECTED_MISS] = (marks[0].kwargs.get("reason", ""), bool(marks[0].kwargs.get("strict", False)))


def sweep_name(item) -> str:
    """The sweep a seed test belongs to: its file, function and any parameter besides the seed."""
    others = [getattr(v, "__name__", str(v)) for k, v in item.callspec.params.items() if k not in ("seed", "n_effects")]
    return f"{item.path.name}::{item.originalname}" + (f"[{'-'.join(others)}]" if others else "")


class Seed:
    """One seed test's handle on its sweep: whether the sweep is a known miss, and the outcome's recorder."""

    def __init__(self, item, record_property):
        self.expected_miss = item.stash.get(EXPECTED_MISS, None)
        self._entry = {"sweep": sweep_name(item), "planned": item.get_closest_marker("sweep").args[0],
                       "expected_miss": self.expected_miss}
        self._record_property = record_property

    def record(self, clean, hidden, detected, false_positives, failures):
        """Record this seed's counts: effects hidden, detected, falsely found, and the misses' descriptions."""
        self._record_property(PROPERTY, dict(self._entry, clean=clean, hidden=hidden, detected=detected,
                                             false_positives=false_positives, failures=list(failures)))


def collect(user_properties):
    """Add the seed outcome among a test report's properties to its sweep's totals."""
    for key, outcome in user_properties:
        if key != PROPERTY:
            continue
        totals = SWEEPS.setdefault(outcome["sweep"], {
            "planned": outcome["planned"], "expected_miss": outcome["expected_miss"], "seeds": 0, "effect_seeds": 0,
            "clean_seeds": 0, "hidden": 0, "detected": 0, "false_positives": 0, "clean_findings": 0, "failures": []})
        totals["seeds"] += 1
        totals["clean_seeds" if outcome["clean"] else "effect_seeds"] += 1
        for name in ("hidden", "detected", "false_positives"):
            totals[name] += outcome[name]
        totals["clean_findings"] += outcome["false_positives"] if outcome["clean"] else 0
        totals["failures"] += outcome["failures"]


def rates_line(totals) -> tuple:
    """(whether the rates hold, one line of them): detection, false positives with effects, findings on clean data."""
    detection = totals["detected"] / totals["hidden"] if totals["hidden"] else 1.0
    spurious = (totals["false_positives"] - totals["clean_findings"]) / max(totals["effect_seeds"], 1)
    held = detection >= MIN_DETECTION and spurious <= 1.0 - MIN_DETECTION and totals["clean_findings"] == 0
    return held, (f"detected {totals['detected']}/{totals['hidden']} = {detection:.0%} (at least {MIN_DETECTION:.0%}), "
                  f"false positives {spurious:.0%} of {totals['effect_seeds']} records with effects "
                  f"(at most {1 - MIN_DETECTION:.0%}), {totals['clean_findings']} findings in "
                  f"{totals['clean_seeds']} clean records (none)")


def judge() -> tuple:
    """(whether every complete sweep met its rates as expected, one line per sweep with the misses of failed ones)."""
    passed, lines = True, []
    for name, totals in sorted(SWEEPS.items()):
        if totals["seeds"] < totals["planned"]:
            lines.append(f"{name}: not judged, {totals['seeds']} of {totals['planned']} seeds recorded")
            continue
        held, line = rates_line(totals)
        miss = totals["expected_miss"]
        if miss is None:
            verdict, failed = ("passed", False) if held else ("FAILED", True)
        else:
            verdict, failed = (("XPASS(strict)" if miss[1] else "XPASS") + f" expected to miss: {miss[0]}",
                               miss[1]) if held else (f"expected miss: {miss[0]}", False)
        lines.append(f"{name}: {verdict}: {line}")
        if failed and not held:
            lines += [f"    {failure}" for failure in totals["failures"]]
        passed &= not failed
    return passed, lines
