"""The physical limit of an up step: duty u_hi until p_ic reaches the new reference, then the feedforward.

No controller spools faster (thesis 4.2.1): rise times are reported as ratios to it.
"""

from dataclasses import dataclass

import numpy as np

from ecuboost.calibration import Calibration
from ecuboost.metrics import step_metrics
from ecuboost.tuning.verify import POST_S, PRE_S, RATE_HZ, Case, StepRow, plant_parameters

THROTTLE_PCT = 100.0
"""Throttle of the limit step, as in the verification cases (%)."""


def feedforward_duty(cal: Calibration, p_ref_kPa, N_rpm):
    """The calibration's u_ff (%) at p_ref (kPa) and N (rpm)."""
    from ecuboost.controller import OUT_U_FF, Controller

    controller = Controller(cal)
    controller.step(float(p_ref_kPa), float(p_ref_kPa), float(N_rpm))
    return float(controller.out[OUT_U_FF])


def limit_run(case: Case):
    """(columns at RATE_HZ from the step, time at u_hi s, feedforward duty %) of ``case``'s limit step."""
    from ecuboost.sim.schedule import Schedule
    from ecuboost.sim.simulate import ROW_NAMES, Loop

    cal = Calibration.from_dict(case.cal, "physical-limit case")
    N, r1 = case.N_rpm, case.r1_kPa
    c = case.conditions
    loop = Loop(plant_parameters(case.plant_file, case.overrides), cal, c)
    loop.run(Schedule.constant(N, THROTTLE_PCT, p_ref_kPa=case.r0_kPa), loop.steps_for(c.warmup_s + PRE_S))
    probe, ticks = loop.copy(), 0
    full = Schedule.constant(N, THROTTLE_PCT, cal.u_hi)
    while probe.p_ic_kPa < r1 and ticks * cal.Ts < POST_S:
        probe.run(full, probe.steps_for(cal.Ts), closed=False)
        ticks += 1
    u_hi_s, u_ff = ticks * cal.Ts, feedforward_duty(cal, r1, N)
    inputs = ([[N, THROTTLE_PCT, cal.u_hi, np.nan]] if ticks else []) + [[N, THROTTLE_PCT, u_ff, np.nan]]
    schedule = Schedule(np.array([0.0, u_hi_s][:len(inputs)]), np.array(inputs), np.zeros(len(inputs)))
    rows = loop.record(schedule, POST_S, RATE_HZ, closed=False)
    columns = {name: rows[:, ROW_NAMES.index(name)] for name in ("wg_dc", "p_ic")}
    return {"t": np.arange(len(rows)) / RATE_HZ, **columns}, u_hi_s, u_ff


@dataclass(frozen=True)
class LimitRow(StepRow):
    """A limit StepRow with time at u_hi (s) and the following feedforward duty (%)."""

    u_hi_s: float
    u_ff_pct: float

    def to_dict(self) -> dict:
        """Plain dict: where, u_hi_s, u_ff_pct, metrics."""
        return super().to_dict("u_hi_s", "u_ff_pct")


def limit_case(case: Case) -> list:
    """The LimitRow of ``case``."""
    run, u_hi_s, u_ff = limit_run(case)
    metrics = step_metrics(run["t"], run["p_ic"], 0.0, case.r0_kPa, case.r1_kPa)
    return [LimitRow.of(case, case.r0_kPa, case.r1_kPa, 1, metrics, u_hi_s=u_hi_s, u_ff_pct=u_ff)]


def rise_ratios(limit, rows, plant=None):
    """Per speed: up-step rise of ``rows`` over the limit's."""
    ratios = {}
    for row in limit:
        own = rows.at(row.N_rpm, "up", plant or row.plant).rise_s
        ratios[row.N_rpm] = float(own / row.rise_s) if row.rise_s > 0 else float("nan")
    return ratios
