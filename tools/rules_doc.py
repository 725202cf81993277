"""Write the tune studies' rules list (ecuboost.tuning.ruletext) into docs/tuning.md between its markers.

Run: ``python tools/rules_doc.py``. The list is generated from the text the report quotes, so the
docs state each rule as the report does; tests/test_tuning_ruletext.py checks that they agree.
"""

from pathlib import Path

from ecuboost.tuning import ruletext

DOC = Path(__file__).resolve().parent.parent / "docs" / "tuning.md"


def main():
    """Replace the text between the markers of docs/tuning.md by ruletext.markdown()."""
    text = DOC.read_text(encoding="utf-8")
    start, end = text.index(ruletext.BEGIN), text.index(ruletext.END) + len(ruletext.END)
    DOC.write_text(text[:start] + ruletext.markdown() + text[end:], encoding="utf-8")


if __name__ == "__main__":
    main()
