"""docs/controller.md's calibration table from the spec: ``python -m ecuboost.calibration.reference FILE``."""

import math
import sys
from pathlib import Path

from ecuboost.calibration.rules import Gain
from ecuboost.calibration.spec import FIELDS, SECTIONS, SameAs

BEGIN = "<!-- calibration-table -->"
END = "<!-- /calibration-table -->"


def _default(field) -> str:
    """Docs text of a field's default."""
    if field.required:
        return "required"
    if isinstance(field.default, SameAs):
        return f"= `{field.default.key}`"
    if isinstance(field.default, bool):
        return str(field.default).lower()
    default = field.default.value[0] if isinstance(field.default, Gain) else field.default
    if isinstance(default, float) and math.isinf(default):
        return "absent: off"
    if field.default == "":
        return '`""`'
    return f"{default:g}"


def _key(field) -> str:
    """Docs text of a field's key."""
    return f"`[{field.section}] {field.name}`" if field.section else f"`{field.name}`"


def markdown_table() -> str:
    """Markdown table: key, unit, default, rule, meaning."""
    optional = {s.name for s in SECTIONS if s.optional}
    rows = ["| key | unit | default | rule | meaning |", "|---|---|---|---|---|"]
    for field in FIELDS:
        meaning = field.comment + (" (optional section)" if field.section in optional else "")
        cells = (_key(field), field.unit or "—", _default(field), field.rule.text(), meaning)
        rows.append("| " + " | ".join(cell.replace("|", "\\|") for cell in cells) + " |")
    return "\n".join(rows)


def with_table(text) -> str:
    """``text`` with the table between BEGIN and END renewed."""
    head, _, rest = text.partition(BEGIN + "\n")
    _, _, tail = rest.partition(END)
    return f"{head}{BEGIN}\n{markdown_table()}\n{END}{tail}"


def main(argv=None) -> int:
    """Rewrite the table in the markdown file given."""
    path = Path((argv or sys.argv[1:])[0])
    path.write_text(with_table(path.read_text()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
