"""Tune studies as data: candidate calibrations run as closed-loop cases, their rows keyed, and a rule that judges them.

A :class:`Study` names its candidates (the values the report shows), holds per candidate the
:class:`~ecuboost.tuning.verify.Case` list to run and the rule that compares the candidates' rows
with a baseline's; :meth:`Study.run` returns a :class:`StudyResult`, which the report renders and
``results.json`` stores. :class:`Rows` keys every metrics row by plant, speed, step direction and
repetition, so a study's rules look rows up instead of counting positions.
"""

from dataclasses import dataclass, field
from typing import Callable

from ecuboost.tuning.rules import as_dict
from ecuboost.tuning.verify import NOMINAL, StepRow, run_case


@dataclass(frozen=True)
class Key:
    """Where a metrics row belongs: plant name, speed (rpm), direction ("up"/"down"), repetition (1, 2 …), FF error."""

    plant: str
    N_rpm: float
    direction: str
    repetition: int = 1
    ff_error: float = 0.0

    @classmethod
    def of(cls, row) -> "Key":
        """The key of ``row`` (a verify.StepRow)."""
        return cls(row.plant, row.N_rpm, row.direction, row.repetition, row.ff_error)


class Rows:
    """Metrics rows in run order, looked up by :class:`Key`; ``select`` narrows them by key or row fields."""

    def __init__(self, rows=()):
        """Keep ``rows`` (verify.StepRow) in order and index them by key."""
        self.rows = list(rows)
        self._index = {Key.of(row): row for row in self.rows}

    def __iter__(self):
        return iter(self.rows)

    def __len__(self):
        return len(self.rows)

    def __getitem__(self, key: Key) -> StepRow:
        return self._index[key]

    def at(self, N_rpm, direction, plant=NOMINAL, repetition=1, ff_error=0.0) -> StepRow:
        """The row of speed ``N_rpm`` (rpm), step ``direction``, ``plant``, ``repetition`` and feedforward error."""
        return self._index[Key(plant, N_rpm, direction, repetition, ff_error)]

    def select(self, **fields) -> "Rows":
        """The rows whose fields equal ``fields`` (e.g. plant=NOMINAL, direction="up"), in order."""
        return Rows(row for row in self.rows if all(getattr(row, name) == value for name, value in fields.items()))

    def matching(self, other: "Rows") -> list:
        """(row of ``other``, row here) pairs for every row here, in this order, by key."""
        return [(other[Key.of(row)], row) for row in self.rows]

    def to_table(self) -> dict:
        """The rows as one table, JSON-ready: {"columns": [field names], "rows": [[values per row], ...]}."""
        dicts = [row.to_dict() for row in self.rows]
        columns = list(dict.fromkeys(name for row in dicts for name in row))
        return {"columns": columns, "rows": [[row.get(name) for name in columns] for row in dicts]}


@dataclass
class StudyResult:
    """A study's outcome: candidates, their rows, the baseline rows, the rule's effects and the adopted index."""

    name: str
    candidates: list
    rows: list
    baseline: Rows = None
    effects: list = field(default_factory=list)
    adopted: int = None

    def all_rows(self) -> Rows:
        """Every candidate's rows in one Rows (for studies whose candidates differ in a key field)."""
        return Rows(row for rows in self.rows for row in rows)

    @property
    def chosen(self):
        """The adopted candidate, or None."""
        return None if self.adopted is None else self.candidates[self.adopted]

    def chosen_rows(self) -> Rows:
        """The adopted candidate's rows, or the baseline's when none is adopted."""
        return self.baseline if self.adopted is None else self.rows[self.adopted]

    def to_dict(self) -> dict:
        """The result as a JSON-ready dict."""
        return {"candidates": self.candidates, "rows": [rows.to_table() for rows in self.rows],
                "baseline": None if self.baseline is None else self.baseline.to_table(),
                "effects": [as_dict(effect) for effect in self.effects], "adopted": self.adopted}


@dataclass
class Study:
    """Candidates (report values), per candidate its cases, ``rule(baseline, rows list) -> (effects, adopted)``, and
    ``simulate(case) -> rows`` (module-level, so workers can run it)."""

    name: str
    candidates: list
    cases: list
    rule: Callable = None
    baseline: Rows = None
    simulate: Callable = run_case

    def run(self, runner) -> StudyResult:
        """Run every candidate's cases on ``runner`` (a sweep.Runner) in one map; judge them by the rule."""
        flat = [case for cases in self.cases for case in cases]
        results = runner.map(self.simulate, flat)
        rows, start = [], 0
        for cases in self.cases:
            rows.append(Rows(row for result in results[start:start + len(cases)] for row in result))
            start += len(cases)
        effects, adopted = self.rule(self.baseline, rows) if self.rule else ([], None)
        return StudyResult(self.name, list(self.candidates), rows, self.baseline, effects, adopted)
