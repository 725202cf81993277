"""The studies' rule texts: docs/tuning.md lists them as generated, and they carry the thresholds the rules use."""

from pathlib import Path

from ecuboost.tuning import rules, ruletext

DOC = Path(__file__).resolve().parent.parent / "docs" / "tuning.md"


def test_docs_list_the_rules_as_generated():
    assert ruletext.markdown() in DOC.read_text(encoding="utf-8"), "rerun tools/rules_doc.py"


def test_every_rule_is_listed_once_with_its_threshold():
    listed = ruletext.markdown()
    for text in ruletext.RULES.values():
        assert listed.count(text[1:]) == 1
    assert "at most 5 − 1 kPa" in ruletext.LAMBDA and "at most 5 % longer" in ruletext.BAND
    assert "overshoot ≤ 6 kPa" in ruletext.ADAPTATION_TARGET and "within 1.5× the settling" in ruletext.ADAPTATION_TARGET
    assert "more than 2 kPa above the nominal one, or settling more than 2 times slower" == ruletext.DEGRADED.replace(
        "overshoot ", "", 1)
    assert ruletext.target_errors_text() == "-20 % and +20 %"


def test_a_changed_threshold_shows_in_the_text(monkeypatch):
    import importlib

    monkeypatch.setattr(rules, "ADAPTED_OVERSHOOT_KPA", 7.5)
    try:
        assert "overshoot ≤ 7.5 kPa" in importlib.reload(ruletext).ADAPTATION_TARGET
    finally:
        monkeypatch.undo()
        importlib.reload(ruletext)
