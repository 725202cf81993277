"""The automated tune (thesis 3.4): per speed sweep, step, identify, design; then the calibration."""

from dataclasses import dataclass, field

import numpy as np

from ecuboost.errors import ExperimentRejected
from ecuboost.tuning import experiments, feedforward
from ecuboost.tuning.identify import Limits, identify_measured
from ecuboost.tuning.imc import design

SWEEP_DUTIES_PCT = tuple(float(u) for u in range(0, 101, 5))
"""Duty levels (%) of the steady-state sweep."""
STEP_KPA = 30.0
"""Size of the verification reference step (kPa); identification steps the duty over the same range."""
RANGE_FRACTION = 0.6
"""Largest part of a speed's boost range a reference step may span."""
MIN_DUTY_STEP_PCT = 3.0
"""Smallest duty step (%) used for identification."""


@dataclass
class SpeedResult:
    """Everything measured and derived at one speed (kPa, %, s, rpm)."""

    N_rpm: float
    duties_pct: np.ndarray
    boost_kPa: np.ndarray
    active_pct: tuple
    r0_kPa: float
    r1_kPa: float
    steps: list = field(default_factory=list)
    identified: list = field(default_factory=list)
    rejected: list = field(default_factory=list)
    model: dict = field(default_factory=dict)


ADAPTATION_SECTION = "feedforward_adaptation"
"""Calibration section of the feedforward adaptation."""
INTEGRAL_SECTION = "integral"
"""Calibration section of the integral structure without a band."""


def reference_levels(duties_pct, boost_kPa, N_rpm, step_kPa=STEP_KPA):
    """Step levels r0 < r1 (kPa) around the middle of the range."""
    lo, hi = feedforward.active_region(duties_pct, boost_kPa, N_rpm)
    p_lo, p_hi = np.interp([lo, hi], np.sort(duties_pct), np.maximum.accumulate(np.asarray(boost_kPa)))
    step = min(step_kPa, RANGE_FRACTION * (p_hi - p_lo))
    mid = 0.5 * (p_lo + p_hi)
    return (lo, hi), round(mid - step / 2, 1), round(mid + step / 2, 1)


def combine(identified):
    """One model from several: mean K, delay and mean eq. 3.2a coefficients T², 2Tζ."""
    a2 = float(np.mean([r.T ** 2 for r in identified]))
    a1 = float(np.mean([2.0 * r.T * r.zeta for r in identified]))
    T = a2 ** 0.5
    return {"K": float(np.mean([r.K for r in identified])), "zeta": a1 / (2.0 * T), "T": T,
            "delay_s": float(np.mean([r.delay_s for r in identified]))}


def tune_speed(rig, N_rpm, progress=lambda text: None, step_kPa=STEP_KPA) -> SpeedResult:
    """Sweep, step and identify at ``N_rpm``."""
    progress(f"{N_rpm:.0f} rpm: duty sweep")
    boost = experiments.duty_sweep(rig, N_rpm, SWEEP_DUTIES_PCT)
    active, r0, r1 = reference_levels(SWEEP_DUTIES_PCT, boost, N_rpm, step_kPa)
    u0, u1 = feedforward.duty_for_boost(SWEEP_DUTIES_PCT, boost, [r0, r1], N_rpm)
    if u1 - u0 < MIN_DUTY_STEP_PCT:
        mid = 0.5 * (u0 + u1)
        u0, u1 = mid - MIN_DUTY_STEP_PCT / 2, mid + MIN_DUTY_STEP_PCT / 2
    result = SpeedResult(N_rpm, np.array(SWEEP_DUTIES_PCT), boost, active, r0, r1)
    limits = Limits(active_region_pct=active)
    for a, b in ((u0, u1), (u1, u0)):
        progress(f"{N_rpm:.0f} rpm: duty step {a:.1f} -> {b:.1f} %")
        data = experiments.step_experiment(rig, N_rpm, float(a), float(b))
        result.steps.append(data)
        try:
            result.identified.append(identify_measured(data, limits))
        except ExperimentRejected as exc:
            result.rejected.append(str(exc))
            progress(f"{N_rpm:.0f} rpm: rejected: {exc}")
    if not result.identified:
        raise ExperimentRejected(f"{N_rpm:.0f} rpm: no step experiment was usable: {'; '.join(result.rejected)}")
    result.model = combine(result.identified)
    return result


def gain_tables(speeds, models, lam_s, Ts_s):
    """[pid] gain tables over N (rpm) at ``lam_s`` (s)."""
    gains = [design(m["K"], m["zeta"], m["T"], lam_s, Ts_s, delay_s=m["delay_s"]) for m in models]
    axis = [float(N) for N in speeds]
    return {name: {"N": axis, "value": [float(getattr(g, name)) for g in gains]} for name in ("Kp", "Ki", "Kd", "Tf")}


def band_entry(i_band_kPa):
    """``pid.i_band_kPa`` entry: kPa, or {N = [...], value = [...]}."""
    if not isinstance(i_band_kPa, dict):
        return float(i_band_kPa)
    axis = sorted(i_band_kPa)
    return {"N": [float(N) for N in axis], "value": [float(i_band_kPa[N]) for N in axis]}


def calibration_dict(base, results, lam_s, schedule, notes, *, i_band_kPa=None, adaptation=None, integral=None):
    """File-layout calibration of ``base`` with the tuned values; the base's band, adaptation and [integral] dropped."""
    speeds = [r.N_rpm for r in results]
    p_ref, N, duty = feedforward.build_map(speeds, [r.duties_pct for r in results], [r.boost_kPa for r in results])
    d = base.to_dict()
    d["notes"] = notes
    pid = {key: value for key, value in d["pid"].items() if key != "i_band_kPa"}
    d["pid"] = {**pid, **gain_tables(speeds, [r.model for r in results], lam_s, base.Ts),
                **({} if i_band_kPa is None else {"i_band_kPa": band_entry(i_band_kPa)})}
    d["gain_schedule"] = dict(schedule)
    d.pop(ADAPTATION_SECTION, None)
    if adaptation is not None:
        d[ADAPTATION_SECTION] = dict(adaptation)
    d.pop(INTEGRAL_SECTION, None)
    if integral is not None:
        d[INTEGRAL_SECTION] = dict(integral)
        d["pid"].pop("i_band_kPa", None)
    d["feedforward"] = {"p_ref": [float(p) for p in p_ref], "N": [float(n) for n in N],
                        "duty": [[round(float(u), 3) for u in row] for row in duty]}
    return d
