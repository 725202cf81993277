"""The tune studies' rules: targets, candidate effects against a baseline, adoption; rows compared by study.Key.
"""

from dataclasses import dataclass, fields, replace

import numpy as np

from ecuboost.tuning.verify import NOMINAL

OVERSHOOT_TARGET_KPA = 5.0
"""Thesis target overshoot of a reference step (kPa, section 4.2)."""
LAMBDA_MARGIN_KPA = 1.0
"""λ margin: the worst overshoot over all speeds stays this far below the target (kPa)."""
DEGRADED_OVERSHOOT_KPA = 2.0
"""FF study: overshoot beyond the nominal one (kPa) that degrades a response."""
DEGRADED_SETTLING = 2.0
"""FF study: also degraded when settling this many times slower than nominal, or never."""
BAND_MAX_SLOWDOWN = 0.05
"""Largest fraction a band may lengthen the nominal plant's mean up-step rise time by."""
ADAPTED_OVERSHOOT_KPA = 6.0
"""Adaptation target: overshoot (kPa) after the repetitions, without oscillation."""
ADAPTED_SETTLING = 1.5
"""Adaptation target: settling within this many times the exact feedforward's."""


@dataclass(frozen=True)
class ScheduleEffect:
    """Kp schedule vs none: rise gains, overshoot cost and excess (kPa), new bad steps."""

    up_rise_gain: float
    rise_gain: float | None
    overshoot_cost_kPa: float
    excess_change_kPa: float | None
    oscillating: int | None
    unsettled: int


@dataclass(frozen=True)
class BandEffect:
    """Integrator band vs none: rise gains, overshoot, excess (kPa), IAE (kPa s), new bad steps."""

    up_rise_gain: float
    rise_gain: float
    worst_kPa: float
    meets_target: bool
    excess_kPa: float
    excess_change_kPa: float
    iae_kPa_s: float
    oscillating: int
    unsettled: int


@dataclass(frozen=True)
class AdaptationEffect:
    """FF adaptation vs none (None: not run): steps met, overshoot (kPa), IAE (kPa s), bad steps."""

    met: int | None
    met_off: int | None
    met_all: int | None
    met_all_off: int | None
    steps: int | None
    steps_all: int | None
    worst_kPa: float | None
    worst_off_kPa: float | None
    iae_kPa_s: float | None
    iae_off_kPa_s: float | None
    oscillating: int | None
    exact_degraded: int


@dataclass(frozen=True)
class SpeedEffect:
    """At one speed: steps met, exact FF reachable and degraded, worst overshoot (kPa)."""

    met: int
    steps: int
    reachable: bool
    exact_degraded: int
    worst_kPa: float


def as_dict(effect):
    """Effect, {N rpm: effect} or None as JSON."""
    if isinstance(effect, dict):
        return {key: as_dict(value) for key, value in effect.items()}
    return None if effect is None else {f.name: getattr(effect, f.name) for f in fields(effect)}


def worst(rows, key="overshoot_kPa"):
    """Largest ``key`` over ``rows``."""
    return max(getattr(row, key) for row in rows)


def acceptable(rows, limit_kPa=OVERSHOOT_TARGET_KPA):
    """All rows overshoot <= ``limit_kPa``, none oscillates."""
    return all(row.overshoot_kPa <= limit_kPa and not row.oscillating for row in rows)


def excess(rows, target_kPa=OVERSHOOT_TARGET_KPA):
    """Overshoot beyond ``target_kPa`` summed (kPa)."""
    return float(sum(max(row.overshoot_kPa - target_kPa, 0.0) for row in rows))


def unsettled(row):
    """Never reaches 90 % of its change, or never settles."""
    return not (np.isfinite(row.rise_s) and np.isfinite(row.settling_s))


def rise_gain(off, on):
    """Mean 1 − rise_on/rise_off over matching rows."""
    return float(1.0 - np.nanmean([b.rise_s / a.rise_s for a, b in on.matching(off)]))


def new_oscillating(off, on):
    """Rows oscillating in ``on`` only."""
    return sum(r.oscillating for r in on) - sum(r.oscillating for r in off)


def new_unsettled(off, on):
    """Rows unsettled in ``on`` only."""
    return sum(unsettled(b) and not unsettled(a) for a, b in on.matching(off))


def choose_lambda(rows_by_lambda, target_kPa=OVERSHOOT_TARGET_KPA, margin_kPa=LAMBDA_MARGIN_KPA):
    """Smallest λ (s) meeting ``target_kPa − margin_kPa`` at all speeds, or None."""
    for lam in sorted(rows_by_lambda):
        if acceptable(rows_by_lambda[lam], target_kPa - margin_kPa):
            return lam
    return None


def schedule_effect(off, on):
    """ScheduleEffect vs off."""
    up_on, up_off = (rows.select(plant=NOMINAL, direction="up") for rows in (on, off))
    plants = {row.plant for row in on}
    return ScheduleEffect(up_rise_gain=rise_gain(up_off, up_on), rise_gain=rise_gain(off, on),
                          overshoot_cost_kPa=max(worst(on.select(plant=p)) - worst(off.select(plant=p)) for p in plants),
                          excess_change_kPa=excess(on) - excess(off), oscillating=new_oscillating(off, on),
                          unsettled=new_unsettled(off, on))


ALL_PLANTS_EFFECTS = ("rise_gain", "excess_change_kPa", "oscillating")
"""schedule_effect fields needing every plant's rows."""


def nominal_schedule_effect(off, on):
    """schedule_effect on nominal rows (cost, unsettled: lower bounds; ALL_PLANTS_EFFECTS None)."""
    return replace(schedule_effect(off, on), **dict.fromkeys(ALL_PLANTS_EFFECTS))


def schedule_ruled_out(effect):
    """Fails choose_schedule on the nominal plant already."""
    return effect.up_rise_gain <= 0 or effect.overshoot_cost_kPa > 0 or effect.unsettled > 0


def choose_schedule(effects):
    """Schedule cutting nominal up-step rise most, no more overshoot, oscillation or unsettling."""
    fine = [(-e.up_rise_gain, e.excess_change_kPa, i) for i, e in enumerate(effects)
            if e.up_rise_gain > 0 and e.overshoot_cost_kPa <= 0 and e.excess_change_kPa <= 0
            and e.oscillating <= 0 and e.unsettled == 0]
    return min(fine)[2] if fine else None


def band_effect(off, on):
    """BandEffect vs none."""
    on_nominal, off_nominal = on.select(plant=NOMINAL), off.select(plant=NOMINAL)
    return BandEffect(up_rise_gain=rise_gain(off_nominal.select(direction="up"), on_nominal.select(direction="up")),
                      rise_gain=rise_gain(off_nominal, on_nominal), worst_kPa=worst(on_nominal),
                      meets_target=acceptable(on_nominal), excess_kPa=excess(on),
                      excess_change_kPa=excess(on) - excess(off), iae_kPa_s=float(sum(row.iae_kPa_s for row in on)),
                      oscillating=new_oscillating(off, on), unsettled=new_unsettled(off, on))


def choose_band(effects, max_slowdown=BAND_MAX_SLOWDOWN):
    """Admissible band meeting the nominal target, then least excess, least IAE; or None."""
    fine = [(not e.meets_target, e.excess_kPa, e.iae_kPa_s, i) for i, e in enumerate(effects)
            if band_admissible(e, max_slowdown)]
    return min(fine)[3] if fine else None


def band_admissible(effect, max_slowdown=BAND_MAX_SLOWDOWN):
    """Less excess, no slower up steps, no new bad step."""
    return (effect.up_rise_gain >= -max_slowdown and effect.oscillating <= 0 and effect.unsettled == 0
            and effect.excess_change_kPa < 0)


def degraded(row, nominal):
    """FF-study ``row`` clearly worse than its speed's ``nominal``."""
    slow = not np.isfinite(row.settling_s) or row.settling_s > DEGRADED_SETTLING * max(nominal.settling_s, 0.1)
    return slow or row.overshoot_kPa > nominal.overshoot_kPa + DEGRADED_OVERSHOOT_KPA


def ff_error_limits(errors, rows, nominal, repetition=1):
    """Per (speed, direction): smallest negative and positive degrading FF errors."""
    limits = {}
    for row0 in nominal:
        key = (row0.N_rpm, row0.direction)
        bad = [error for error in errors if degraded(rows.at(*key, row0.plant, repetition, error), row0)]
        limits[key] = (max([e for e in bad if e < 0], default=None), min([e for e in bad if e > 0], default=None))
    return limits


def adapted_ok(row, exact):
    """``row`` meets the adaptation target against ``exact``."""
    settles = np.isfinite(row.settling_s) and row.settling_s <= ADAPTED_SETTLING * exact.settling_s
    return bool(row.overshoot_kPa <= ADAPTED_OVERSHOOT_KPA and not row.oscillating and settles)


def exact_row(rows, row, repetition):
    """``row``'s exact-FF step at ``repetition``."""
    return rows.at(row.N_rpm, row.direction, row.plant, repetition, 0.0)


def reachable(off, row):
    """Exact FF meets the target unadapted; else no adaptation can be asked to."""
    exact = exact_row(off, row, row.repetition)
    return adapted_ok(exact, exact)


def met(rows, off, repetition, errors):
    """Reachable steps meeting the target."""
    return sum(adapted_ok(r, exact_row(rows, r, repetition)) for r in rows.select(repetition=repetition)
               if r.ff_error in errors and reachable(off, r))


def adaptation_effect(off, on, repetition, errors):
    """AdaptationEffect vs none at ``repetition``, reachable steps."""
    last_on, last_off = on.select(repetition=repetition), off.select(repetition=repetition)
    every = sorted({r.ff_error for r in on})
    return AdaptationEffect(
        met=met(on, off, repetition, errors), met_off=met(off, off, repetition, errors),
        met_all=met(on, off, repetition, every), met_all_off=met(off, off, repetition, every),
        steps=sum(r.ff_error in errors and reachable(off, r) for r in last_on),
        steps_all=sum(reachable(off, r) for r in last_on),
        worst_kPa=worst(r for r in last_on if r.ff_error in errors),
        worst_off_kPa=worst(r for r in last_off if r.ff_error in errors),
        iae_kPa_s=float(sum(r.iae_kPa_s for r in last_on)), iae_off_kPa_s=float(sum(r.iae_kPa_s for r in last_off)),
        oscillating=sum(b.oscillating and not a.oscillating for a, b in last_on.matching(last_off) if reachable(off, a)),
        exact_degraded=exact_degraded(off, on))


def exact_degraded(off, on):
    """Exact-FF steps of ``on`` degraded against ``off``."""
    return sum(degraded(b, a) for a, b in on.matching(off) if b.ff_error == 0.0 and reachable(off, a))


TARGET_EFFECTS = ("met", "met_off", "steps", "worst_kPa", "worst_off_kPa")
"""adaptation_effect fields needing the target errors' rows."""
ALL_ERRORS_EFFECTS = ("met_all", "steps_all", "met_all_off", "iae_kPa_s", "iae_off_kPa_s", "oscillating")
"""adaptation_effect fields needing every FF error's rows."""


def target_effect(off, on, repetition, errors):
    """adaptation_effect at target errors and exact FF."""
    return replace(adaptation_effect(off, on, repetition, errors), **dict.fromkeys(ALL_ERRORS_EFFECTS))


def exact_effect(off, on):
    """adaptation_effect of exact-FF rows."""
    return AdaptationEffect(**dict.fromkeys(TARGET_EFFECTS + ALL_ERRORS_EFFECTS), exact_degraded=exact_degraded(off, on))


def shown_adaptation(effects):
    """Shown when none is adopted: most met, least overshoot."""
    judged = [i for i, e in enumerate(effects) if e.met is not None]
    return min(judged, key=lambda i: (-effects[i].met, effects[i].worst_kPa), default=0)


def speed_effect(on, off, N_rpm, repetition, errors):
    """SpeedEffect at ``N_rpm`` vs ``off``."""
    at_speed = on.select(N_rpm=N_rpm)
    judged = [r for r in at_speed.select(repetition=repetition) if r.ff_error in errors or r.ff_error == 0.0]
    exact = [r for r in at_speed if r.ff_error == 0.0]
    return SpeedEffect(met=sum(adapted_ok(r, exact_row(on, r, repetition)) for r in judged), steps=len(judged),
                       reachable=all(reachable(off, r) for r in judged if r.ff_error == 0.0),
                       exact_degraded=sum(degraded(r, exact_row(off, r, r.repetition)) for r in exact),
                       worst_kPa=worst(judged))


def speed_ok(effect):
    """All steps met, exact FF reachable, none degraded."""
    return effect.met == effect.steps and effect.reachable and effect.exact_degraded == 0


def choose_adaptation(effects):
    """Adaptation meeting more steps, none newly oscillating or degraded; most met, least overshoot, IAE."""
    fine = [(-e.met, -e.met_all, e.worst_kPa, e.iae_kPa_s, i) for i, e in enumerate(effects)
            if e.met_all > e.met_all_off and e.oscillating <= 0 and e.exact_degraded == 0]
    return min(fine)[4] if fine else None
