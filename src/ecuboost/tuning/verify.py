"""Closed-loop verification cases on the plant simulator (thesis chapter 4): reference steps and their metrics.

A :class:`Case` is one closed-loop run at one engine speed with one calibration, a feedforward
error and a plant (name and parameter overrides): from the start reference, ``steps`` reference
steps alternating between its two levels; :func:`run_case` simulates it and returns one metrics
row per step. Studies (:mod:`ecuboost.tuning.study`) build lists of cases and run them through
:class:`ecuboost.tuning.sweep.Runner`.
"""

import functools
from dataclasses import asdict, dataclass

import numpy as np

from ecuboost.calibration import Calibration
from ecuboost.metrics import StepMetrics, step_metrics
from ecuboost.plant.conditions import Conditions

WARMUP_S = 15.0
"""Closed-loop time at the initial reference from a plant at rest, not recorded (s); the turbo settles in it."""
CONDITIONS = Conditions(warmup_s=WARMUP_S)
"""Ambient, plant step and warm-up of every verification case (standard ambient, 1 ms, WARMUP_S)."""
PRE_S = 1.0
"""Recorded closed-loop time at the initial reference before the first step (s)."""
POST_S = 6.0
"""Recorded closed-loop time after each reference step (s)."""
RATE_HZ = 100.0
"""Sample rate of the recorded closed-loop signals (Hz)."""
DIRECTIONS = ("up", "down")
"""Reference steps verified at every speed: r0 → r1 and back r1 → r0."""
NOMINAL = "nominal plant"
"""Name of the plant as the parameters (file or shipped ones) give it, without overrides."""
PLANT_VARIATIONS = {
    "actuator delay 0.15 s": (("actuator.delay_s", 0.15),),
    "position gain x0.8": (("actuator.gain_ratio", 0.8),),
    "p_ic sensor lag 50 ms": (("sensor.p_ic_lag_s", 0.05),),
    "duty hysteresis 2 %": (("actuator.hysteresis_pct", 2.0),),
}
"""Plant-parameter overrides of the robustness study: the final calibration on a plant that differs."""
PLANTS = {NOMINAL: (), **PLANT_VARIATIONS}
"""The nominal plant and its variations: name → ('section.key', value) overrides."""


@dataclass(frozen=True)
class Case:
    """Closed loop at N_rpm with calibration ``cal`` (file-layout dict): ``steps`` steps r0 → r1 → r0 … (kPa)."""

    N_rpm: float
    r0_kPa: float
    r1_kPa: float
    cal: dict
    ff_error: float = 0.0
    overrides: tuple = ()
    plant_file: str = None
    conditions: Conditions = CONDITIONS
    plant: str = NOMINAL
    steps: int = 1

    @property
    def levels_kPa(self):
        """Reference before the first step and after each step (kPa)."""
        return [self.r0_kPa if k % 2 == 0 else self.r1_kPa for k in range(self.steps + 1)]

    @property
    def sim_s(self):
        """Closed-loop seconds this case simulates (warm-up included) (s)."""
        return self.conditions.warmup_s + PRE_S + self.steps * POST_S


@dataclass(frozen=True)
class StepRow(StepMetrics):
    """One reference step of a case: its metrics, and where it ran: plant, speed (rpm), levels (kPa), FF error,
    direction, repetition."""

    plant: str
    N_rpm: float
    r0_kPa: float
    r1_kPa: float
    ff_error: float
    direction: str
    repetition: int

    WHERE = ("plant", "N_rpm", "r0_kPa", "r1_kPa", "ff_error", "direction", "repetition")
    """The fields that say where the step ran, first in a table."""

    @classmethod
    def of(cls, case: "Case", r0_kPa, r1_kPa, repetition, metrics: StepMetrics, **extra) -> "StepRow":
        """The row of the step ``r0_kPa`` → ``r1_kPa`` (kPa) of ``case`` with ``metrics`` (``extra``: subclass fields)."""
        return cls(**asdict(metrics), plant=case.plant, N_rpm=case.N_rpm, r0_kPa=r0_kPa, r1_kPa=r1_kPa,
                   ff_error=case.ff_error, direction="up" if r1_kPa > r0_kPa else "down", repetition=repetition,
                   **extra)

    def to_dict(self, *middle) -> dict:
        """The row as a plain dict: the WHERE fields, the ``middle`` ones, then the metrics."""
        row = asdict(self)
        return {**{name: row[name] for name in (*self.WHERE, *middle)}, **row}


def scaled_feedforward(cal: dict, r0_kPa, error) -> dict:
    """Calibration dict whose feedforward step from ``r0_kPa`` is scaled by ``1 + error`` at every speed."""
    ff = cal["feedforward"]
    lo, hi = cal["pid"]["u_lo"], cal["pid"]["u_hi"]
    rows = []
    for row in ff["duty"]:
        base = float(np.interp(r0_kPa, ff["p_ref"], row))
        rows.append([float(np.clip(base + (1.0 + error) * (d - base), lo, hi)) for d in row])
    return {**cal, "feedforward": {**ff, "duty": rows}}


@functools.lru_cache(maxsize=32)
def plant_parameters(plant_file=None, overrides=()):
    """Plant parameters from ``plant_file`` (default: the shipped ones) with ('section.key', value) overrides."""
    from ecuboost.plant import load_plant_parameters

    params = load_plant_parameters(plant_file)
    return params.with_overrides(dict(overrides), "plant variation") if overrides else params


def simulate(case: Case) -> dict:
    """Simulate ``case`` in compiled code; return measured-data columns (t s, p_ic kPa, wg_dc %, ...), steps from PRE_S."""
    from ecuboost.sim.schedule import Schedule
    from ecuboost.sim.simulate import simulate_closed_loop

    cal = Calibration.from_dict(scaled_feedforward(case.cal, case.r0_kPa, case.ff_error), "verification case")
    inputs = [[case.N_rpm, 100.0, np.nan, r] for r in case.levels_kPa]
    knots = np.array([0.0] + [PRE_S + k * POST_S for k in range(case.steps)])
    schedule = Schedule(knots, np.array(inputs), np.zeros(len(knots)))
    return simulate_closed_loop(plant_parameters(case.plant_file, case.overrides), cal, schedule,
                                PRE_S + case.steps * POST_S, sample_rate_Hz=RATE_HZ, conditions=case.conditions)


TRACE_COLUMNS = ("t", "p_ref", "p_ic", "wg_dc")
"""Columns of a closed-loop run the report plots (s, kPa, kPa, %)."""


def step_rows(case: Case, run) -> list:
    """Per reference step of ``case`` its StepRow, from the closed-loop ``run`` (simulate's columns)."""
    levels = case.levels_kPa
    rows = []
    for k in range(case.steps):
        start, end = round((PRE_S + k * POST_S) * RATE_HZ), round((PRE_S + (k + 1) * POST_S) * RATE_HZ)
        t_step = PRE_S if k == 0 else float(run["t"][start])
        metrics = step_metrics(run["t"][:end + 1], run["p_ic"][:end + 1], t_step, levels[k], levels[k + 1])
        rows.append(StepRow.of(case, levels[k], levels[k + 1], k // 2 + 1, metrics))
    return rows


def run_case(case: Case) -> list:
    """Run one case; return its StepRow per reference step."""
    return step_rows(case, simulate(case))


def run_traced(case: Case) -> tuple:
    """Run one case; return its StepRows and the TRACE_COLUMNS of the run (for the report's figures)."""
    run = simulate(case)
    return step_rows(case, run), {name: run[name] for name in TRACE_COLUMNS}


def speed_cases(results, cal, plant_file=None, *, ff_error=0.0, plants=None, directions=DIRECTIONS, steps=1):
    """Cases per plant (name → overrides; default nominal) and speed result: the step up ("up") and down ("down")."""
    cases = []
    for plant, overrides in (plants or {NOMINAL: ()}).items():
        for r in results:
            for direction in directions:
                start, end = (r.r0_kPa, r.r1_kPa) if direction == "up" else (r.r1_kPa, r.r0_kPa)
                cases.append(Case(r.N_rpm, start, end, cal, ff_error, tuple(overrides), plant_file, plant=plant,
                                  steps=steps))
    return cases
