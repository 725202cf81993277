"""The tune studies' rules: targets, the effect of a candidate against a baseline, and which candidate to adopt.

Rows are :class:`ecuboost.tuning.study.Rows`: metrics rows keyed by plant, speed, direction and
repetition; a candidate's rows are compared with the baseline's row of the same key.
"""

import numpy as np

from ecuboost.tuning.verify import NOMINAL

OVERSHOOT_TARGET_KPA = 5.0
"""Thesis target overshoot of a reference step (section 4.2) (kPa)."""
LAMBDA_MARGIN_KPA = 1.0
"""λ selection margin: the largest overshoot over all speeds must stay this far below the target (kPa)."""
DEGRADED_OVERSHOOT_KPA = 2.0
"""FF study: a response is degraded when its overshoot exceeds the nominal one by this (kPa) ..."""
DEGRADED_SETTLING = 2.0
"""... or its settling time exceeds this many times the nominal one (or it does not settle)."""
SCHEDULE_MAX_SLOWDOWN = 0.05
"""A schedule may lengthen the mean rise time by at most this fraction."""
BAND_MAX_SLOWDOWN = 0.05
"""A band may lengthen the mean rise time of the up steps on the nominal plant by at most this fraction."""


def worst(rows, key="overshoot_kPa"):
    """Largest ``key`` over ``rows`` (metric dicts)."""
    return max(row[key] for row in rows)


def acceptable(rows, limit_kPa=OVERSHOOT_TARGET_KPA):
    """Tell whether every row overshoots at most ``limit_kPa`` and none oscillates."""
    return all(row["overshoot_kPa"] <= limit_kPa and not row["oscillating"] for row in rows)


def excess(rows, target_kPa=OVERSHOOT_TARGET_KPA):
    """Total overshoot beyond ``target_kPa`` over ``rows`` (kPa)."""
    return float(sum(max(row["overshoot_kPa"] - target_kPa, 0.0) for row in rows))


def unsettled(row):
    """Tell whether a step never reaches 90 % of its change or never settles into the band."""
    return not (np.isfinite(row["rise_s"]) and np.isfinite(row["settling_s"]))


def rise_gain(off, on):
    """Mean over matching rows of 1 − rise_on/rise_off (NaN ratios left out)."""
    return float(1.0 - np.nanmean([b["rise_s"] / a["rise_s"] for a, b in on.matching(off)]))


def new_oscillating(off, on):
    """Oscillating rows of ``on`` minus those of ``off`` (a negative count: fewer)."""
    return sum(r["oscillating"] for r in on) - sum(r["oscillating"] for r in off)


def choose_lambda(rows_by_lambda, target_kPa=OVERSHOOT_TARGET_KPA, margin_kPa=LAMBDA_MARGIN_KPA):
    """Smallest λ (s) whose rows meet ``target_kPa − margin_kPa`` at every speed; None if none does."""
    for lam in sorted(rows_by_lambda):
        if acceptable(rows_by_lambda[lam], target_kPa - margin_kPa):
            return lam
    return None


def schedule_effect(off, on):
    """Over all rows: rise-time gain (mean of 1 − rise_on/rise_off), worst-overshoot cost, excess change (kPa)."""
    return {"rise_gain": rise_gain(off, on),
            "overshoot_cost_kPa": float(worst(on) - worst(off)),
            "excess_change_kPa": excess(on) - excess(off),
            "oscillating": new_oscillating(off, on)}


def choose_schedule(effects, max_slowdown=SCHEDULE_MAX_SLOWDOWN):
    """Index of the candidate that most reduces the overshoot beyond the target, no slower, no new oscillation; or None."""
    fine = [(e["excess_change_kPa"], -e["rise_gain"], i) for i, e in enumerate(effects)
            if e["rise_gain"] >= -max_slowdown and e["oscillating"] <= 0 and (e["excess_change_kPa"] < 0 or
                                                    (e["excess_change_kPa"] == 0 and e["rise_gain"] > 0))]
    return min(fine)[2] if fine else None


def band_effect(off, on):
    """Band vs none: rise gains, worst overshoot (kPa), target met, excess (kPa), IAE (kPa s), new oscillating/unsettled."""
    on_nominal, off_nominal = on.select(plant=NOMINAL), off.select(plant=NOMINAL)
    return {"up_rise_gain": rise_gain(off_nominal.select(direction="up"), on_nominal.select(direction="up")),
            "rise_gain": rise_gain(off_nominal, on_nominal),
            "worst_kPa": worst(on_nominal),
            "meets_target": acceptable(on_nominal),
            "excess_kPa": excess(on),
            "excess_change_kPa": excess(on) - excess(off),
            "iae_kPa_s": float(sum(row["iae_kPa_s"] for row in on)),
            "oscillating": new_oscillating(off, on),
            "unsettled": sum(unsettled(b) and not unsettled(a) for a, b in on.matching(off))}


def choose_band(effects, max_slowdown=BAND_MAX_SLOWDOWN):
    """Index of the band to adopt, or None: reduces the excess, no slower, no new oscillating or unsettled step.

    Among those: first the ones meeting the target on the nominal plant, then the least overshoot
    beyond the target over all plants, then the least total IAE.
    """
    fine = [(not e["meets_target"], e["excess_kPa"], e["iae_kPa_s"], i) for i, e in enumerate(effects)
            if e["up_rise_gain"] >= -max_slowdown and e["oscillating"] <= 0 and e["unsettled"] == 0
            and e["excess_change_kPa"] < 0]
    return min(fine)[3] if fine else None


def degraded(row, nominal):
    """Tell whether FF-study ``row`` responds clearly worse than the ``nominal`` row of its speed."""
    slow = not np.isfinite(row["settling_s"]) or row["settling_s"] > DEGRADED_SETTLING * max(nominal["settling_s"], 0.1)
    return slow or row["overshoot_kPa"] > nominal["overshoot_kPa"] + DEGRADED_OVERSHOOT_KPA


def ff_error_limits(errors, rows_by_error, nominal):
    """Per (speed, direction) of ``nominal``: the smallest negative and positive FF step errors that degrade the step."""
    limits = {}
    for row0 in nominal:
        key = (row0["N_rpm"], row0["direction"])
        bad = [error for error, rows in zip(errors, rows_by_error)
               if degraded(rows.at(*key, plant=row0["plant"]), row0)]
        limits[key] = (max([e for e in bad if e < 0], default=None), min([e for e in bad if e > 0], default=None))
    return limits
