"""The tune's studies as :class:`~ecuboost.tuning.study.Study` values."""

from dataclasses import dataclass, field, replace

import numpy as np

from ecuboost.tuning import pipeline, rules
from ecuboost.tuning.limit import limit_case
from ecuboost.tuning.study import Rows, Study, StudyResult
from ecuboost.tuning.verify import NOMINAL, PLANTS, speed_cases

SCHEDULE_E1_KPA = 5.0
"""Schedule e1 (kPa): below it the IMC Kp0 acts unchanged."""
SCHEDULE_E2_KPA = (10.0, 15.0, 20.0, 25.0)
"""Schedule e2 candidates (kPa): where the P term alone saturates the duty."""
SCHEDULE_OFF = {"e1": SCHEDULE_E1_KPA, "e2": SCHEDULE_E2_KPA[1], "kp_beta": 1.0}
"""Kp schedule off (kp_beta = 1)."""
LAMBDAS_S = (0.5, 0.7, 1.0, 1.3, 1.7, 2.2, 3.0, 4.0, 5.0)
"""λ candidates (s)."""
I_BANDS_KPA = (3.0, 4.0, 6.0, 8.0, 10.0, 12.0, 15.0, 20.0)
"""Integrator band candidates (kPa): integrate only while |e| is within."""
FF_ERRORS = (-0.20, -0.15, -0.10, -0.05, 0.0, 0.05, 0.10, 0.15, 0.20)
"""FF step errors of the section 4.2 and adaptation studies (fractions of the step)."""
TARGET_FF_ERRORS = (-0.20, 0.20)
"""FF errors the adaptation must cope with (fractions of the step)."""
REPETITIONS = 5
"""Up/down step pairs per FF-error case; the adaptation learns across them."""
ADAPTATIONS = tuple({"enabled": True, "rate_per_s": rate, "band_kPa": band, "limit_pct": 15.0}
                    for band in (2.0, 4.0) for rate in (0.25, 0.5, 1.0, 2.0))
"""Adaptation candidates ([feedforward_adaptation] tables)."""


def band_text(band) -> str:
    """Band as text, e.g. "10 kPa (4 kPa at 2500 rpm)"."""
    if band is None:
        return "none"
    if not isinstance(band, dict):
        return f"{band:g} kPa"
    values = list(band.values())
    common = max(values, key=values.count)
    others = [f"{b:g} kPa at {N:.0f} rpm" for N, b in band.items() if b != common]
    return f"{common:g} kPa" + (f" ({', '.join(others)})" if others else "")


def adaptation_text(adaptation, short=False) -> str:
    """[feedforward_adaptation] as text: "off" or rate (1/s), band (kPa), limit (%)."""
    if not (adaptation or {}).get("enabled"):
        return "off"
    rate = f"rate {adaptation['rate_per_s']:g}/s"
    return rate if short else f"{rate}, band {adaptation['band_kPa']:g} kPa, limit {adaptation['limit_pct']:g} %"


@dataclass(frozen=True)
class Settings:
    """Study choices: λ (s), Kp schedule (e1, e2 kPa, kp_beta), band (kPa, {N rpm: kPa}), tables or None."""

    lam_s: float
    schedule: dict = field(default_factory=lambda: dict(SCHEDULE_OFF))
    i_band_kPa: float = None
    adaptation: dict = None
    integral: dict = None

    def but(self, **changes) -> "Settings":
        """Copy with ``changes``."""
        return replace(self, **changes)

    @property
    def kp_beta_neg(self) -> float:
        """Kp factor for negative errors (default kp_beta)."""
        return self.schedule.get("kp_beta_neg", self.schedule["kp_beta"])

    def summary(self) -> str:
        """The report's one line."""
        s = self.schedule
        return (f"λ = {self.lam_s:g} s; Kp schedule e1 = {s['e1']:g} kPa, e2 = {s['e2']:g} kPa, "
                f"kp_beta = {s['kp_beta']:g}, kp_beta_neg = {self.kp_beta_neg:g}; integrator band "
                f"{band_text(self.i_band_kPa)}; feedforward adaptation {adaptation_text(self.adaptation)}")

    def brief(self) -> str:
        """The tune's closing line."""
        return (f"lambda {self.lam_s:g} s; integrator band {band_text(self.i_band_kPa)}; kp_beta "
                f"{self.schedule['kp_beta']:g} / {self.kp_beta_neg:g}; feedforward adaptation "
                f"{adaptation_text(self.adaptation, short=True)}")

    def notes(self, speeds):
        """Provenance for the calibration's ``notes``."""
        band = band_text(self.i_band_kPa) if self.integral is None else "none ([integral] on the predicted error)"
        integral = "" if self.integral is None else (f"; [integral] Ki x{self.integral['ki_beta']:g} beyond "
                                                     f"{self.integral['ki_e2_kPa']:g} kPa, bound "
                                                     f"{self.integral['limit_rel']:g} u_ff + {self.integral['limit_pct']:g} %")
        return (f"ecuboost tune: IMC-PID (eq. 3.3) at lambda = {self.lam_s:g} s from duty steps at "
                f"{', '.join(f'{r.N_rpm:.0f}' for r in speeds)} rpm; Kp schedule kp_beta = "
                f"{self.schedule['kp_beta']:g}, kp_beta_neg = {self.kp_beta_neg:g}; integrator band {band}; "
                f"feedforward adaptation {adaptation_text(self.adaptation)}{integral}")


@dataclass(frozen=True)
class Design:
    """Base Calibration, per-speed results and plant file the studies vary around."""

    base: object
    speeds: list
    plant_file: str = None

    def calibration(self, settings: Settings) -> dict:
        """File-layout calibration of ``settings``."""
        return pipeline.calibration_dict(self.base, self.speeds, settings.lam_s, settings.schedule,
                                         settings.notes(self.speeds), i_band_kPa=settings.i_band_kPa,
                                         adaptation=settings.adaptation, integral=settings.integral)

    def cases(self, settings: Settings, plants=None, **options) -> list:
        """Verification cases on ``plants`` (default nominal)."""
        return speed_cases(self.speeds, self.calibration(settings), self.plant_file, plants=plants, **options)


def saturating_schedule(results, cal, e2_kPa):
    """Kp schedule (e1, e2 kPa, kp_beta) saturating the duty at |e| = e2 at every speed."""
    ff, pid = cal["feedforward"], cal["pid"]
    needed = 1.0
    for r in results:
        kp0 = float(np.interp(r.N_rpm, pid["Kp"]["N"], pid["Kp"]["value"]))
        row = [float(np.interp(r.N_rpm, ff["N"], column)) for column in zip(*ff["duty"])]
        headroom = pid["u_hi"] - float(np.interp(r.r1_kPa, ff["p_ref"], row))
        needed = max(needed, headroom / (kp0 * e2_kPa))
    return {"e1": SCHEDULE_E1_KPA, "e2": float(e2_kPa), "kp_beta": float(np.ceil(2.0 * needed) / 2.0)}


def _lambda_rule(baseline, rows):
    """(no effects, choose_lambda's index)."""
    lam = rules.choose_lambda(dict(zip(LAMBDAS_S, rows)))
    return [], None if lam is None else LAMBDAS_S.index(lam)


def _schedule_rule(baseline, rows):
    """(effects, choose_schedule's index)."""
    effects = [rules.schedule_effect(baseline, on) for on in rows]
    return effects, rules.choose_schedule(effects)


def _band_rule(baseline, rows):
    """(effects, choose_band's index)."""
    effects = [rules.band_effect(baseline, on) for on in rows]
    return effects, rules.choose_band(effects)


def _adaptation_rule(baseline, rows):
    """(last repetition's effects, choose_adaptation's index)."""
    effects = [rules.adaptation_effect(baseline, on, REPETITIONS, TARGET_FF_ERRORS) for on in rows]
    return effects, rules.choose_adaptation(effects)


def lambda_study(design: Design) -> Study:
    """Both steps at each speed per λ, schedule off."""
    return Study("lambda", list(LAMBDAS_S), [design.cases(Settings(lam)) for lam in LAMBDAS_S], _lambda_rule)


def band_study(design: Design, settings: Settings, baseline) -> Study:
    """Bands on all plants vs ``baseline``."""
    cases = [design.cases(settings.but(i_band_kPa=band), PLANTS) for band in I_BANDS_KPA]
    return Study("i_band", list(I_BANDS_KPA), cases, _band_rule, baseline)


def schedule_candidates(design: Design, settings: Settings) -> list:
    """Per e2: the symmetric schedule and the up-only one (kp_beta_neg = 1)."""
    off_cal = design.calibration(settings.but(schedule=dict(SCHEDULE_OFF)))
    candidates = []
    for e2 in SCHEDULE_E2_KPA:
        up = saturating_schedule(design.speeds, off_cal, e2)
        candidates += [{**up, "kp_beta_neg": up["kp_beta"]}, {**up, "kp_beta_neg": 1.0}]
    return candidates


def schedule_study(design: Design, settings: Settings, baseline) -> Study:
    """Kp schedules on all plants vs ``baseline``."""
    candidates = schedule_candidates(design, settings)
    cases = [design.cases(settings.but(schedule=s), PLANTS) for s in candidates]
    return Study("schedule", candidates, cases, _schedule_rule, baseline)


def run_schedule_study(design: Design, settings: Settings, baseline, runner) -> StudyResult:
    """schedule_study, variations only for candidates the nominal plant keeps."""
    study = schedule_study(design, settings, baseline)
    nominal = {NOMINAL: PLANTS[NOMINAL]}
    first = Study("schedule", study.candidates, [design.cases(settings.but(schedule=s), nominal)
                                                 for s in study.candidates]).run(runner)
    off_nominal = baseline.select(plant=NOMINAL)
    effects = [rules.nominal_schedule_effect(off_nominal, rows) for rows in first.rows]
    open_ = [i for i, e in enumerate(effects) if not rules.schedule_ruled_out(e)]
    varied = {name: overrides for name, overrides in PLANTS.items() if name != NOMINAL}
    more = Study("schedule", [study.candidates[i] for i in open_],
                 [design.cases(settings.but(schedule=study.candidates[i]), varied) for i in open_]).run(runner)
    rows = list(first.rows)
    for i, extra in zip(open_, more.rows):
        rows[i] = Rows([*rows[i], *extra])
        effects[i] = rules.schedule_effect(baseline, rows[i])
    return StudyResult("schedule", list(study.candidates), rows, baseline, effects, rules.choose_schedule(effects))


def limit_study(design: Design, settings: Settings) -> Study:
    """The up step at each speed at the physical limit."""
    return Study("limit", ["u_hi until p_ic reaches r1"], [design.cases(settings, directions=("up",))],
                 simulate=limit_case)


def _error_cases(design, settings, errors=FF_ERRORS, speeds_rpm=None):
    """REPETITIONS step pairs per speed and FF error."""
    return [case for err in np.atleast_1d(errors)
            for case in design.cases(settings, ff_error=float(err), directions=("up",), steps=2 * REPETITIONS)
            if speeds_rpm is None or case.N_rpm in speeds_rpm]


def ff_error_study(design: Design, settings: Settings) -> Study:
    """Every FF error at each speed, unadapted (thesis 4.2)."""
    return Study("ff_error", list(FF_ERRORS), [_error_cases(design, settings.but(adaptation=None), err)
                                               for err in FF_ERRORS])


def adaptation_bands(band_result) -> list:
    """The adopted band and the next wider admissible one."""
    if band_result is None or band_result.adopted is None:
        return [None]
    wider = [band for band, effect in zip(band_result.candidates, band_result.effects)
             if band > band_result.chosen and rules.band_admissible(effect)]
    return [band_result.chosen] + wider[:1]


def adaptation_candidates(bands) -> list:
    """Each adaptation at each band."""
    return [{"feedforward_adaptation": dict(a), "i_band_kPa": band} for band in bands for a in ADAPTATIONS]


def _adapted(settings: Settings, candidate) -> Settings:
    """``settings`` with ``candidate``'s adaptation and band."""
    return settings.but(adaptation=candidate["feedforward_adaptation"], i_band_kPa=candidate["i_band_kPa"])


def adaptation_study(design: Design, settings: Settings, baseline, bands) -> Study:
    """FF-error cases per adaptation vs ``baseline``."""
    candidates = adaptation_candidates(bands)
    cases = [_error_cases(design, _adapted(settings, c)) for c in candidates]
    return Study("adaptation", candidates, cases, _adaptation_rule, baseline)


def run_adaptation_study(design: Design, settings: Settings, baseline, bands, runner) -> StudyResult:
    """adaptation_study, skipping runs that cannot change the choice; unknown effects None."""
    candidates = adaptation_candidates(bands)
    result = StudyResult("adaptation", candidates, [Rows() for _ in candidates], baseline)

    def extend(indices, errors, effect):
        """Rows of ``errors`` for ``indices``, and effects."""
        more = Study("adaptation", [candidates[i] for i in indices],
                     [_error_cases(design, _adapted(settings, candidates[i]), errors) for i in indices]).run(runner)
        for i, extra in zip(indices, more.rows):
            result.rows[i] = Rows(sorted([*result.rows[i], *extra], key=lambda row: row.ff_error))
            result.effects[i] = effect(baseline, result.rows[i])

    def target(off, rows):
        """Effects at target errors and exact FF."""
        return rules.target_effect(off, rows, REPETITIONS, TARGET_FF_ERRORS)

    def full(off, rows):
        """Effects at every error."""
        return rules.adaptation_effect(off, rows, REPETITIONS, TARGET_FF_ERRORS)

    result.effects = [None] * len(candidates)
    extend(range(len(candidates)), [0.0], rules.exact_effect)
    extend([i for i, e in enumerate(result.effects) if e.exact_degraded == 0], TARGET_FF_ERRORS, target)
    rest = [err for err in FF_ERRORS if err != 0.0 and err not in TARGET_FF_ERRORS]
    for met in sorted({e.met for e in result.effects if e.met is not None}, reverse=True):
        group = [i for i, e in enumerate(result.effects) if e.met == met]
        extend(group, rest, full)
        chosen = rules.choose_adaptation([result.effects[i] for i in group])
        if chosen is not None:
            result.adopted = group[chosen]
            return result
    shown = rules.shown_adaptation(result.effects)
    if result.effects[shown].met is None:
        extend([shown], TARGET_FF_ERRORS, target)
    if result.effects[shown].met_all is None:
        extend([shown], rest, full)
    return result


def _speed_band_rule(baseline, rows):
    """({N rpm: effects} per pair, {N rpm: widest band passing speed_ok})."""
    effects, adopted = [], {}
    for k in range(0, len(rows), 2):
        on, off = rows[k], rows[k + 1]
        effect = {N: rules.speed_effect(on, off, N, REPETITIONS, TARGET_FF_ERRORS)
                  for N in sorted({row.N_rpm for row in on})}
        effects += [effect, None]
        for N, e in effect.items():
            if rules.speed_ok(e):
                adopted[N] = k      # candidates run from the narrowest band to the widest
    return effects, adopted


def missing_speeds(design: Design, adapted, off) -> list:
    """Speeds (rpm) where ``adapted`` misses the target."""
    return [r.N_rpm for r in design.speeds
            if not rules.speed_ok(rules.speed_effect(adapted, off, r.N_rpm, REPETITIONS, TARGET_FF_ERRORS))]


def run_speed_band_study(design: Design, settings: Settings, speeds_rpm, runner) -> StudyResult:
    """Narrower bands at ``speeds_rpm``, with and without adaptation; per speed the widest passing."""
    bands = [band for band in I_BANDS_KPA if settings.i_band_kPa is None or band < settings.i_band_kPa]
    candidates = [{"feedforward_adaptation": adaptation, "i_band_kPa": band}
                  for band in bands for adaptation in (settings.adaptation, None)]
    judged = sorted(set(TARGET_FF_ERRORS) | {0.0})
    result = Study("speed_band", candidates, [_error_cases(design, _adapted(settings, c), judged, speeds_rpm)
                                              for c in candidates], _speed_band_rule).run(runner)
    pairs = [(N, i) for N, k in result.adopted.items() for i in (k, k + 1)]
    rest = [err for err in FF_ERRORS if err not in judged]
    more = Study("speed_band", [candidates[i] for _, i in pairs],
                 [_error_cases(design, _adapted(settings, candidates[i]), rest, [N]) for N, i in pairs]).run(runner)
    for (N, i), extra in zip(pairs, more.rows):
        result.rows[i] = Rows(sorted([*result.rows[i], *extra], key=lambda row: row.ff_error))
    return result


def per_speed_band(design: Design, band, result) -> dict:
    """{N rpm: kPa} of adopted speed bands, else ``band`` (kPa)."""
    return {r.N_rpm: float(result.candidates[result.adopted[r.N_rpm]]["i_band_kPa"]) if r.N_rpm in result.adopted
            else float(band) for r in design.speeds}


def with_speeds(rows, result, index_of) -> Rows:
    """``rows`` with adopted speeds' rows from their candidates."""
    replaced = {N: result.rows[index_of(k)].select(N_rpm=N) for N, k in result.adopted.items()}
    return Rows([row for row in rows if row.N_rpm not in replaced]
                + [row for part in replaced.values() for row in part])
