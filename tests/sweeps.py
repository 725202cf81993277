"""Seeded sweeps as one test per seed, the sweep's rates (detection and false positives, coverage) judged once.

A seed test records its outcome (``Seed.record``, a test property that pytest-xdist carries to the controlling
process); ``collect`` adds the outcomes up there, ``judge`` gives each complete sweep's verdict at the end of the
session. An ``xfail(strict=True)`` mark on a sweep's tests applies to the sweep's rates, not to each seed.
"""

import pytest

MIN_DETECTION = 0.95
"""Least share of hidden effects detected, and 1 - the largest share of false positives per record with effects."""
MIN_COVERAGE = 0.9
"""Least share of fitted coordinates whose 95 % interval holds the hidden value."""
EXPECTED_MISS = pytest.StashKey()
"""Stash key of a seed test: (reason, strict) of its sweep's known miss."""
PROPERTY = "sweep"
SWEEPS = {}
"""Sweep name -> rule, planned seeds, known miss, seeds recorded, summed counts, misses, table rows (controller)."""


def seeds(effect_seeds, clean_seeds):
    """Decorator: a detection sweep, one test per seed with effects (id effect-S) and per clean seed (clean-S)."""
    cases = ([pytest.param(s, None, id=f"effect-{s}") for s in effect_seeds]
             + [pytest.param(s, 0, id=f"clean-{s}") for s in clean_seeds])
    return cases_of("seed, n_effects", cases, "detection")


def cases_of(argnames, cases, rule):
    """Decorator: a sweep judged by RULES[rule], one test per case of ``argnames`` (pytest.parametrize's)."""
    def decorate(test):
        marked = pytest.mark.sweep(len(cases), rule, argnames.replace(" ", "").split(","))(test)
        return pytest.mark.parametrize(argnames, cases)(marked)
    return decorate


def is_seed_test(item) -> bool:
    """Whether ``item`` is one case of a sweep (parametrized by ``seeds`` or ``cases_of``)."""
    return item.get_closest_marker("sweep") is not None


def move_expected_miss(item):
    """Take a seed test's xfail mark off the seed and keep it for its sweep's verdict."""
    marks = [m for m in item.own_markers if m.name == "xfail"]
    if marks:
        item.own_markers[:] = [m for m in item.own_markers if m.name != "xfail"]
        item.stash[EXPECTED_MISS] = (marks[0].kwargs.get("reason", ""), bool(marks[0].kwargs.get("strict", False)))


def sweep_name(item) -> str:
    """The sweep a seed test belongs to: its file, function and any parameter besides the sweep's own."""
    own = item.get_closest_marker("sweep").args[2]
    others = [getattr(v, "__name__", str(v)) for k, v in item.callspec.params.items() if k not in own]
    return f"{item.path.name}::{item.originalname}" + (f"[{'-'.join(others)}]" if others else "")


class Seed:
    """One seed test's handle on its sweep: whether the sweep is a known miss, and the outcome's recorder."""

    def __init__(self, item, record_property):
        planned, rule, _ = item.get_closest_marker("sweep").args
        self.expected_miss = item.stash.get(EXPECTED_MISS, None)
        self._entry = {"sweep": sweep_name(item), "planned": planned, "rule": rule, "expected_miss": self.expected_miss}
        self._record_property = record_property

    def record(self, counts, failures, row=None):
        """Record this seed's counts ({name: n}, the names its rule reads), its misses and a row for a table."""
        self._record_property(PROPERTY, dict(self._entry, counts=counts, failures=list(failures), row=row))


def collect(user_properties):
    """Add the seed outcome among a test report's properties to its sweep's totals."""
    for key, outcome in user_properties:
        if key != PROPERTY:
            continue
        totals = SWEEPS.setdefault(outcome["sweep"], {
            "planned": outcome["planned"], "rule": outcome["rule"], "expected_miss": outcome["expected_miss"],
            "seeds": 0, "counts": {}, "failures": [], "rows": []})
        totals["seeds"] += 1
        for name, n in outcome["counts"].items():
            totals["counts"][name] = totals["counts"].get(name, 0) + n
        totals["failures"] += outcome["failures"]
        totals["rows"] += [outcome["row"]] if outcome.get("row") is not None else []


def detection(counts) -> tuple:
    """(whether the rates hold, one line of them): detection, false positives with effects, findings on clean data."""
    rate = counts["detected"] / counts["hidden"] if counts["hidden"] else 1.0
    spurious = counts["false_positives"] / max(counts["effect_records"], 1)
    held = rate >= MIN_DETECTION and spurious <= 1.0 - MIN_DETECTION and counts["clean_findings"] == 0
    return held, (f"detected {counts['detected']}/{counts['hidden']} = {rate:.0%} (at least {MIN_DETECTION:.0%}), "
                  f"false positives {spurious:.0%} of {counts['effect_records']} records with effects "
                  f"(at most {1 - MIN_DETECTION:.0%}), {counts['clean_findings']} findings in "
                  f"{counts['clean_records']} clean records (none)")


def coverage(counts) -> tuple:
    """(whether the coverage holds, one line of it): fitted coordinates whose interval holds the hidden value."""
    rate = counts["covered"] / counts["fitted"] if counts["fitted"] else 0.0
    return rate >= MIN_COVERAGE, (f"covered {counts['covered']}/{counts['fitted']} = {rate:.0%} "
                                  f"(at least {MIN_COVERAGE:.0%})")


RULES = {"detection": detection, "coverage": coverage}


def judge() -> tuple:
    """(whether every complete sweep met its rates as expected, one line per sweep with the misses of failed ones)."""
    passed, lines = True, []
    for name, totals in sorted(SWEEPS.items()):
        if totals["seeds"] < totals["planned"]:
            lines.append(f"{name}: not judged, {totals['seeds']} of {totals['planned']} seeds recorded")
            continue
        held, line = RULES[totals["rule"]](totals["counts"])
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
