"""Closed-loop verification on the plant simulator (thesis chapter 4): reference steps and their metrics."""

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
    """Closed loop at N_rpm with file-layout ``cal``: ``steps`` steps r0 → r1 → r0 … (kPa)."""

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
        """Reference before and after each step (kPa)."""
        return [self.r0_kPa if k % 2 == 0 else self.r1_kPa for k in range(self.steps + 1)]

    @property
    def sim_s(self):
        """Simulated time with warm-up (s)."""
        return self.conditions.warmup_s + PRE_S + self.steps * POST_S


@dataclass(frozen=True)
class StepRow(StepMetrics):
    """One reference step: where it ran (plant, rpm, kPa, FF error, direction, repetition) and its metrics."""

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
        """Row of step ``r0_kPa`` → ``r1_kPa`` of ``case``."""
        return cls(**asdict(metrics), plant=case.plant, N_rpm=case.N_rpm, r0_kPa=r0_kPa, r1_kPa=r1_kPa,
                   ff_error=case.ff_error, direction="up" if r1_kPa > r0_kPa else "down", repetition=repetition,
                   **extra)

    def to_dict(self, *middle) -> dict:
        """Plain dict: WHERE, ``middle``, metrics."""
        row = asdict(self)
        return {**{name: row[name] for name in (*self.WHERE, *middle)}, **row}


def scaled_feedforward(cal: dict, r0_kPa, error) -> dict:
    """Calibration whose feedforward step from ``r0_kPa`` is scaled by ``1 + error``."""
    ff = cal["feedforward"]
    lo, hi = cal["pid"]["u_lo"], cal["pid"]["u_hi"]
    rows = []
    for row in ff["duty"]:
        base = float(np.interp(r0_kPa, ff["p_ref"], row))
        rows.append([float(np.clip(base + (1.0 + error) * (d - base), lo, hi)) for d in row])
    return {**cal, "feedforward": {**ff, "duty": rows}}


@functools.lru_cache(maxsize=32)
def plant_parameters(plant_file=None, overrides=()):
    """Plant parameters of ``plant_file`` (default shipped) with overrides."""
    from ecuboost.plant import load_plant_parameters

    params = load_plant_parameters(plant_file)
    return params.with_overrides(dict(overrides), "plant variation") if overrides else params


def simulate(case: Case) -> dict:
    """Compiled run of ``case``: columns (t s, p_ic kPa, wg_dc %, ...) from PRE_S before the steps."""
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
    """StepRow per step of ``run``."""
    levels = case.levels_kPa
    rows = []
    for k in range(case.steps):
        start, end = round((PRE_S + k * POST_S) * RATE_HZ), round((PRE_S + (k + 1) * POST_S) * RATE_HZ)
        t_step = PRE_S if k == 0 else float(run["t"][start])
        metrics = step_metrics(run["t"][:end + 1], run["p_ic"][:end + 1], t_step, levels[k], levels[k + 1])
        rows.append(StepRow.of(case, levels[k], levels[k + 1], k // 2 + 1, metrics))
    return rows


def run_case(case: Case) -> list:
    """StepRow per step of ``case``."""
    return step_rows(case, simulate(case))


def run_traced(case: Case) -> tuple:
    """(StepRows, TRACE_COLUMNS) of ``case``."""
    run = simulate(case)
    return step_rows(case, run), {name: run[name] for name in TRACE_COLUMNS}


def speed_cases(results, cal, plant_file=None, *, ff_error=0.0, plants=None, directions=DIRECTIONS, steps=1):
    """Up and down cases per plant and speed result."""
    cases = []
    for plant, overrides in (plants or {NOMINAL: ()}).items():
        for r in results:
            for direction in directions:
                start, end = (r.r0_kPa, r.r1_kPa) if direction == "up" else (r.r1_kPa, r.r0_kPa)
                cases.append(Case(r.N_rpm, start, end, cal, ff_error, tuple(overrides), plant_file, plant=plant,
                                  steps=steps))
    return cases
