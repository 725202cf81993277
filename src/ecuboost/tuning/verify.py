"""Closed-loop verification on the plant simulator (thesis chapter 4): reference steps, feedforward error, Kp schedule, λ.

A :class:`Case` is one closed-loop reference step at one engine speed with one calibration, a
feedforward error and plant-parameter overrides; :func:`run_case` simulates it and returns its
metrics. The studies build lists of cases and run them through :func:`ecuboost.tuning.sweep.run_cases`.
"""

import functools
from dataclasses import dataclass, field

import numpy as np

from ecuboost.calibration import Calibration
from ecuboost.metrics import step_metrics

WARMUP_S = 15.0
"""Closed-loop time at the initial reference from a plant at rest, not recorded (s); the turbo settles in it."""
PRE_S = 1.0
"""Recorded closed-loop time at the initial reference before the step (s)."""
POST_S = 6.0
"""Recorded closed-loop time after the reference step (s)."""
RATE_HZ = 100.0
"""Sample rate of the recorded closed-loop signals (Hz)."""


@dataclass(frozen=True)
class Case:
    """One closed-loop reference step r0 → r1 (kPa) at N_rpm with calibration ``cal`` (file-layout dict)."""

    N_rpm: float
    r0_kPa: float
    r1_kPa: float
    cal: dict
    ff_error: float = 0.0
    overrides: tuple = ()
    plant_file: str = None
    label: dict = field(default_factory=dict)
    p_amb_kPa: float = 101.3
    T_amb_K: float = 298.0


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
    """Simulate ``case`` in compiled code; return measured-data columns (t s, p_ic kPa, wg_dc %, ...), step at PRE_S."""
    from ecuboost.sim.schedule import Schedule
    from ecuboost.sim.simulate import simulate_closed_loop

    cal = Calibration.from_dict(scaled_feedforward(case.cal, case.r0_kPa, case.ff_error), "verification case")
    inputs = [[case.N_rpm, 100.0, np.nan, case.r0_kPa], [case.N_rpm, 100.0, np.nan, case.r1_kPa]]
    schedule = Schedule(np.array([0.0, PRE_S]), np.array(inputs), np.zeros(2))
    return simulate_closed_loop(plant_parameters(case.plant_file, case.overrides), cal, schedule, PRE_S + POST_S,
                                RATE_HZ, case.p_amb_kPa, case.T_amb_K, warmup_s=WARMUP_S)


def run_case(case: Case) -> dict:
    """Run one case; return its label, the step metrics and the simulated seconds."""
    run = simulate(case)
    metrics = step_metrics(run["t"], run["p_ic"], PRE_S, case.r0_kPa, case.r1_kPa)
    return {**case.label, "N_rpm": case.N_rpm, "r0_kPa": case.r0_kPa, "r1_kPa": case.r1_kPa,
            "ff_error": case.ff_error, **metrics.to_dict(),
            "sim_s": WARMUP_S + PRE_S + POST_S}


OVERSHOOT_TARGET_KPA = 5.0
"""Thesis target overshoot of a reference step (section 4.2) (kPa)."""
LAMBDA_MARGIN_KPA = 1.0
"""λ selection margin: the largest overshoot over all speeds must stay this far below the target (kPa)."""
FF_ERRORS = (-0.20, -0.15, -0.10, -0.05, 0.05, 0.10, 0.15, 0.20)
"""Feedforward step errors of the section 4.2 study (fractions of the correct step)."""
DEGRADED_OVERSHOOT_KPA = 2.0
"""FF study: a response is degraded when its overshoot exceeds the nominal one by this (kPa) ..."""
DEGRADED_SETTLING = 2.0
"""... or its settling time exceeds this many times the nominal one (or it does not settle)."""
PLANT_VARIATIONS = {
    "actuator delay 0.15 s": (("actuator.delay_s", 0.15),),
    "position gain x0.8": (("actuator.gain_ratio", 0.8),),
    "p_ic sensor lag 50 ms": (("sensor.p_ic_lag_s", 0.05),),
    "duty hysteresis 2 %": (("actuator.hysteresis_pct", 2.0),),
}
"""Plant-parameter overrides of the robustness study: the final calibration on a plant that differs."""
LAMBDAS_S = (0.5, 0.7, 1.0, 1.3, 1.7, 2.2, 3.0, 4.0, 5.0)
"""Candidate λ values (s) of the λ selection."""
SCHEDULE_E1_KPA = 5.0
"""Schedule e1: below the overshoot target's error scale the IMC Kp0 acts unchanged (kPa)."""
SCHEDULE_E2_KPA = (10.0, 15.0, 20.0, 25.0)
"""Schedule e2 candidates (kPa): the error beyond which the P term alone saturates the duty."""
SCHEDULE_MAX_SLOWDOWN = 0.05
"""A schedule may lengthen the mean rise time by at most this fraction."""
I_BANDS_KPA = (3.0, 4.0, 6.0, 8.0, 10.0, 12.0, 15.0, 20.0)
"""Integrator band candidates (kPa): the integral runs only while |e| is at most the band."""
BAND_MAX_SLOWDOWN = 0.05
"""A band may lengthen the mean rise time of the up steps on the nominal plant by at most this fraction."""


DIRECTIONS = ("up", "down")
"""Reference steps verified at every speed: r0 → r1 and back r1 → r0."""


def speed_cases(results, cal, plant_file=None, ff_error=0.0, label=None, overrides=(), directions=DIRECTIONS):
    """Verification cases per speed result: its r0 → r1 step ("up") and r1 → r0 ("down"), calibration dict ``cal``."""
    cases = []
    for r in results:
        for direction in directions:
            start, end = (r.r0_kPa, r.r1_kPa) if direction == "up" else (r.r1_kPa, r.r0_kPa)
            cases.append(Case(r.N_rpm, start, end, cal, ff_error, tuple(overrides), plant_file,
                              {**(label or {}), "direction": direction}))
    return cases


def row_for(rows, N_rpm, direction):
    """The metrics row of speed ``N_rpm`` and step ``direction`` in ``rows``."""
    return next(row for row in rows if row["N_rpm"] == N_rpm and row["direction"] == direction)


def saturating_schedule(results, cal, e2_kPa):
    """Kp schedule (e1, e2 kPa, kp_beta) whose P term alone saturates the duty at |e| = e2 at every speed."""
    ff, pid = cal["feedforward"], cal["pid"]
    needed = 1.0
    for r in results:
        kp0 = float(np.interp(r.N_rpm, pid["Kp"]["N"], pid["Kp"]["value"]))
        row = [float(np.interp(r.N_rpm, ff["N"], column)) for column in zip(*ff["duty"])]
        headroom = pid["u_hi"] - float(np.interp(r.r1_kPa, ff["p_ref"], row))
        needed = max(needed, headroom / (kp0 * e2_kPa))
    return {"e1": SCHEDULE_E1_KPA, "e2": float(e2_kPa), "kp_beta": float(np.ceil(2.0 * needed) / 2.0)}


def excess(rows, target_kPa=OVERSHOOT_TARGET_KPA):
    """Total overshoot beyond ``target_kPa`` over ``rows`` (kPa)."""
    return float(sum(max(row["overshoot_kPa"] - target_kPa, 0.0) for row in rows))


def schedule_effect(off_rows, on_rows):
    """Rise-time gain (mean over speeds of 1 − rise_on/rise_off), worst-overshoot cost, excess-over-target change (kPa)."""
    ratios = [on["rise_s"] / off["rise_s"] for on, off in zip(on_rows, off_rows)]
    return {"rise_gain": float(1.0 - np.nanmean(ratios)),
            "overshoot_cost_kPa": float(worst(on_rows) - worst(off_rows)),
            "excess_change_kPa": excess(on_rows) - excess(off_rows),
            "oscillating": sum(r["oscillating"] for r in on_rows) - sum(r["oscillating"] for r in off_rows)}


def choose_schedule(effects, max_slowdown=SCHEDULE_MAX_SLOWDOWN):
    """Index of the candidate that most reduces the overshoot beyond the target, no slower, no new oscillation; or None."""
    fine = [(e["excess_change_kPa"], -e["rise_gain"], i) for i, e in enumerate(effects)
            if e["rise_gain"] >= -max_slowdown and e["oscillating"] <= 0 and (e["excess_change_kPa"] < 0 or
                                                    (e["excess_change_kPa"] == 0 and e["rise_gain"] > 0))]
    return min(fine)[2] if fine else None


def unsettled(row):
    """Tell whether a step never reaches 90 % of its change or never settles into the band."""
    return not (np.isfinite(row["rise_s"]) and np.isfinite(row["settling_s"]))


def band_effect(off_rows, on_rows, n_nominal):
    """Band vs none: rise gains, worst overshoot (kPa), target met, excess (kPa), IAE (kPa s), new oscillating/unsettled.

    Both row lists hold the nominal plant's ``n_nominal`` rows first, then the plant variations'.
    """
    up = [(on, off) for on, off in zip(on_rows[:n_nominal], off_rows[:n_nominal]) if on["direction"] == "up"]
    return {"up_rise_gain": float(1.0 - np.nanmean([on["rise_s"] / off["rise_s"] for on, off in up])),
            "rise_gain": schedule_effect(off_rows[:n_nominal], on_rows[:n_nominal])["rise_gain"],
            "worst_kPa": worst(on_rows[:n_nominal]),
            "meets_target": acceptable(on_rows[:n_nominal]),
            "excess_kPa": excess(on_rows),
            "excess_change_kPa": excess(on_rows) - excess(off_rows),
            "iae_kPa_s": float(sum(row["iae_kPa_s"] for row in on_rows)),
            "oscillating": sum(r["oscillating"] for r in on_rows) - sum(r["oscillating"] for r in off_rows),
            "unsettled": sum(unsettled(on) and not unsettled(off) for on, off in zip(on_rows, off_rows))}


def choose_band(effects, max_slowdown=BAND_MAX_SLOWDOWN):
    """Index of the band to adopt, or None: reduces the excess, no slower, no new oscillating or unsettled step.

    Among those: first the ones meeting the target on the nominal plant, then the least overshoot
    beyond the target over all plants, then the least total IAE.
    """
    fine = [(not e["meets_target"], e["excess_kPa"], e["iae_kPa_s"], i) for i, e in enumerate(effects)
            if e["up_rise_gain"] >= -max_slowdown and e["oscillating"] <= 0 and e["unsettled"] == 0
            and e["excess_change_kPa"] < 0]
    return min(fine)[3] if fine else None


def worst(rows, key="overshoot_kPa"):
    """Largest ``key`` over ``rows`` (metric dicts)."""
    return max(row[key] for row in rows)


def acceptable(rows, limit_kPa=OVERSHOOT_TARGET_KPA):
    """Tell whether every row overshoots at most ``limit_kPa`` and none oscillates."""
    return all(row["overshoot_kPa"] <= limit_kPa and not row["oscillating"] for row in rows)


def degraded(row, nominal):
    """Tell whether FF-study ``row`` responds clearly worse than the ``nominal`` row of its speed."""
    slow = not np.isfinite(row["settling_s"]) or row["settling_s"] > DEGRADED_SETTLING * max(nominal["settling_s"], 0.1)
    return slow or row["overshoot_kPa"] > nominal["overshoot_kPa"] + DEGRADED_OVERSHOOT_KPA


def ff_error_limits(rows, nominal_rows):
    """Per (speed, direction): the smallest negative and positive FF step errors (fractions) that degrade the step."""
    limits = {}
    for nominal in nominal_rows:
        N, direction = nominal["N_rpm"], nominal["direction"]
        bad = [row["ff_error"] for row in rows
               if row["N_rpm"] == N and row["direction"] == direction and degraded(row, nominal)]
        limits[N, direction] = (max([e for e in bad if e < 0], default=None),
                                min([e for e in bad if e > 0], default=None))
    return limits


def choose_lambda(rows_by_lambda, target_kPa=OVERSHOOT_TARGET_KPA, margin_kPa=LAMBDA_MARGIN_KPA):
    """Smallest λ (s) whose rows meet ``target_kPa − margin_kPa`` at every speed; None if none does."""
    for lam in sorted(rows_by_lambda):
        if acceptable(rows_by_lambda[lam], target_kPa - margin_kPa):
            return lam
    return None
