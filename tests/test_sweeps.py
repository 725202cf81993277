"""The sweeps' verdicts: detection and false-positive rates over the recorded seeds, known misses strict."""

import pytest
import sweeps


@pytest.fixture(autouse=True)
def no_sweeps(monkeypatch):
    monkeypatch.setattr(sweeps, "SWEEPS", {})


def record(name, planned, outcomes, expected_miss=None, rule="detection"):
    """Collect (clean, hidden, detected, false positives) outcomes of one sweep as a controlling process gets them."""
    for clean, hidden, detected, false_pos in outcomes:
        counts = {"effect_records": int(not clean), "clean_records": int(clean), "hidden": hidden,
                  "detected": detected, "false_positives": 0 if clean else false_pos,
                  "clean_findings": false_pos if clean else 0}
        sweeps.collect([("other", 1), (sweeps.PROPERTY, {
            "sweep": name, "planned": planned, "rule": rule, "expected_miss": expected_miss, "counts": counts,
            "failures": [f"{name}: miss"] * (hidden - detected)})])


def test_a_sweep_at_95_percent_passes_and_one_miss_more_fails():
    record("a", 21, [(False, 1, 1, 0)] * 19 + [(False, 1, 0, 0), (True, 0, 0, 0)])  # 19/20 = 95 %
    record("b", 20, [(False, 1, 1, 0)] * 18 + [(False, 1, 0, 0)] * 2)  # 18/20 = 90 %
    passed, lines = sweeps.judge()
    assert not passed
    assert lines[0].startswith("a: passed: detected 19/20 = 95%")
    assert lines[1].startswith("b: FAILED: detected 18/20 = 90%") and lines[2:] == ["    b: miss"] * 2


def test_false_positives_count_against_the_records_with_effects_and_none_is_allowed_on_clean_data():
    record("one in twenty", 20, [(False, 1, 1, 1)] + [(False, 1, 1, 0)] * 19)
    assert sweeps.judge()[0]
    record("two in twenty", 20, [(False, 1, 1, 1)] * 2 + [(False, 1, 1, 0)] * 18)
    assert not sweeps.judge()[0]
    sweeps.SWEEPS.clear()
    record("clean finding", 21, [(False, 1, 1, 0)] * 20 + [(True, 0, 0, 1)])
    passed, lines = sweeps.judge()
    assert not passed and "1 findings in 1 clean records" in lines[0]


def test_a_known_miss_that_misses_passes_and_one_that_suddenly_holds_fails():
    record("frozen", 2, [(False, 1, 0, 0), (False, 1, 1, 0)], expected_miss=("half found", True))
    assert sweeps.judge() == (True, ["frozen: expected miss: half found: detected 1/2 = 50% (at least 95%), false "
                                     "positives 0% of 2 records with effects (at most 5%), 0 findings in 0 clean "
                                     "records (none)"])
    record("fixed", 1, [(False, 1, 1, 0)], expected_miss=("half found", True))
    passed, lines = sweeps.judge()
    assert not passed and lines[1].startswith("frozen") and lines[0].startswith("fixed: XPASS(strict)")


def test_a_sweep_with_seeds_missing_is_not_judged():
    record("partial", 10, [(False, 1, 0, 0)] * 3)
    assert sweeps.judge() == (True, ["partial: not judged, 3 of 10 seeds recorded"])


def test_a_coverage_sweep_holds_at_90_percent_of_the_fitted_coordinates():
    for name, covered in (("nine", 9), ("eight", 8)):
        sweeps.collect([(sweeps.PROPERTY, {"sweep": name, "planned": 1, "rule": "coverage", "expected_miss": None,
                                           "counts": {"covered": covered, "fitted": 10}, "failures": []})])
    passed, lines = sweeps.judge()
    assert not passed and lines == ["eight: FAILED: covered 8/10 = 80% (at least 90%)",
                                    "nine: passed: covered 9/10 = 90% (at least 90%)"]
