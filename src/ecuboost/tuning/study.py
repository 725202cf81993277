"""Tune studies as data: candidates run as cases, their rows keyed, a rule judging them."""

from dataclasses import dataclass, field
from typing import Callable

from ecuboost.tuning.rules import as_dict
from ecuboost.tuning.verify import NOMINAL, StepRow, run_case


@dataclass(frozen=True)
class Key:
    """Where a row belongs: plant, speed (rpm), direction, repetition, FF error."""

    plant: str
    N_rpm: float
    direction: str
    repetition: int = 1
    ff_error: float = 0.0

    @classmethod
    def of(cls, row) -> "Key":
        """Key of ``row``."""
        return cls(row.plant, row.N_rpm, row.direction, row.repetition, row.ff_error)


class Rows:
    """Metrics rows in run order, looked up by :class:`Key`."""

    def __init__(self, rows=()):
        """Index ``rows`` by key."""
        self.rows = list(rows)
        self._index = {Key.of(row): row for row in self.rows}

    def __iter__(self):
        return iter(self.rows)

    def __len__(self):
        return len(self.rows)

    def __getitem__(self, key: Key) -> StepRow:
        return self._index[key]

    def at(self, N_rpm, direction, plant=NOMINAL, repetition=1, ff_error=0.0) -> StepRow:
        """The row at ``N_rpm`` (rpm), ``direction``, ``plant``, ``repetition``, FF error."""
        return self._index[Key(plant, N_rpm, direction, repetition, ff_error)]

    def select(self, **fields) -> "Rows":
        """Rows whose fields equal ``fields``."""
        return Rows(row for row in self.rows if all(getattr(row, name) == value for name, value in fields.items()))

    def matching(self, other: "Rows") -> list:
        """(row of ``other``, row here) pairs by key."""
        return [(other[Key.of(row)], row) for row in self.rows]

    def to_table(self) -> dict:
        """{"columns": [...], "rows": [[...], ...]}."""
        dicts = [row.to_dict() for row in self.rows]
        columns = list(dict.fromkeys(name for row in dicts for name in row))
        return {"columns": columns, "rows": [[row.get(name) for name in columns] for row in dicts]}


@dataclass
class StudyResult:
    """A study's candidates, rows, baseline rows, effects and adopted index."""

    name: str
    candidates: list
    rows: list
    baseline: Rows = None
    effects: list = field(default_factory=list)
    adopted: int = None

    def all_rows(self) -> Rows:
        """Every candidate's rows in one Rows."""
        return Rows(row for rows in self.rows for row in rows)

    @property
    def chosen(self):
        """The adopted candidate, or None."""
        return None if self.adopted is None else self.candidates[self.adopted]

    def chosen_rows(self) -> Rows:
        """The adopted rows, else the baseline's."""
        return self.baseline if self.adopted is None else self.rows[self.adopted]

    def to_dict(self) -> dict:
        """JSON-ready result."""
        return {"candidates": self.candidates, "rows": [rows.to_table() for rows in self.rows],
                "baseline": None if self.baseline is None else self.baseline.to_table(),
                "effects": [as_dict(effect) for effect in self.effects], "adopted": self.adopted}


@dataclass
class Study:
    """Candidates, their cases, ``rule(baseline, rows list) -> (effects, adopted)``, module-level ``simulate``."""

    name: str
    candidates: list
    cases: list
    rule: Callable = None
    baseline: Rows = None
    simulate: Callable = run_case

    def run(self, runner) -> StudyResult:
        """Run every case on ``runner`` in one map and apply the rule."""
        flat = [case for cases in self.cases for case in cases]
        results = runner.map(self.simulate, flat)
        rows, start = [], 0
        for cases in self.cases:
            rows.append(Rows(row for result in results[start:start + len(cases)] for row in result))
            start += len(cases)
        effects, adopted = self.rule(self.baseline, rows) if self.rule else ([], None)
        return StudyResult(self.name, list(self.candidates), rows, self.baseline, effects, adopted)
