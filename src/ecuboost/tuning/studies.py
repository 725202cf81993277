"""The tune's studies as :class:`~ecuboost.tuning.study.Study` values: candidates, their cases and their rules.

:class:`Settings` are the calibration choices the studies make (λ, Kp schedule, integrator band);
:class:`Design` turns settings into a calibration dict and verification cases for the tuned
speeds. Each ``*_study`` function returns the study of one choice, ready to run.
"""

from dataclasses import dataclass, field, replace

import numpy as np

from ecuboost.tuning import pipeline, rules
from ecuboost.tuning.study import Study
from ecuboost.tuning.verify import PLANTS, speed_cases

SCHEDULE_E1_KPA = 5.0
"""Schedule e1: below the overshoot target's error scale the IMC Kp0 acts unchanged (kPa)."""
SCHEDULE_E2_KPA = (10.0, 15.0, 20.0, 25.0)
"""Schedule e2 candidates (kPa): the error beyond which the P term alone saturates the duty."""
SCHEDULE_OFF = {"e1": SCHEDULE_E1_KPA, "e2": SCHEDULE_E2_KPA[1], "kp_beta": 1.0}
"""Kp schedule switched off (kp_beta = 1; e1, e2 then have no effect)."""
LAMBDAS_S = (0.5, 0.7, 1.0, 1.3, 1.7, 2.2, 3.0, 4.0, 5.0)
"""Candidate λ values (s) of the λ selection."""
I_BANDS_KPA = (3.0, 4.0, 6.0, 8.0, 10.0, 12.0, 15.0, 20.0)
"""Integrator band candidates (kPa): the integral runs only while |e| is at most the band."""
FF_ERRORS = (-0.20, -0.15, -0.10, -0.05, 0.05, 0.10, 0.15, 0.20)
"""Feedforward step errors of the section 4.2 study (fractions of the correct step)."""


@dataclass(frozen=True)
class Settings:
    """The calibration choices of the studies: λ (s), Kp schedule (e1, e2 kPa, kp_beta), integrator band (kPa or None)."""

    lam_s: float
    schedule: dict = field(default_factory=lambda: dict(SCHEDULE_OFF))
    i_band_kPa: float = None

    def but(self, **changes) -> "Settings":
        """These settings with ``changes`` (field = value)."""
        return replace(self, **changes)

    def notes(self, speeds):
        """Provenance text for the calibration's ``notes``."""
        band = "none" if self.i_band_kPa is None else f"{self.i_band_kPa:g} kPa"
        return (f"ecuboost tune: IMC-PID (eq. 3.3) at lambda = {self.lam_s:g} s from duty steps at "
                f"{', '.join(f'{r.N_rpm:.0f}' for r in speeds)} rpm; Kp schedule kp_beta = "
                f"{self.schedule['kp_beta']:g}; integrator band {band}")


@dataclass(frozen=True)
class Design:
    """What the studies vary around: base Calibration, per-speed results (pipeline.SpeedResult), plant file."""

    base: object
    speeds: list
    plant_file: str = None

    def calibration(self, settings: Settings) -> dict:
        """The calibration dict (file layout) of ``settings`` for the tuned speeds."""
        return pipeline.calibration_dict(self.base, self.speeds, settings.lam_s, settings.schedule,
                                         settings.notes(self.speeds), settings.i_band_kPa)

    def cases(self, settings: Settings, plants=None, **options) -> list:
        """Verification cases of ``settings`` on ``plants`` (name → overrides; default nominal), verify.speed_cases options."""
        return speed_cases(self.speeds, self.calibration(settings), self.plant_file, plants=plants, **options)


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


def _lambda_rule(baseline, rows):
    """No effects; the index of the λ that rules.choose_lambda selects (None: none qualifies)."""
    lam = rules.choose_lambda(dict(zip(LAMBDAS_S, rows)))
    return [], None if lam is None else LAMBDAS_S.index(lam)


def _schedule_rule(baseline, rows):
    """Effects of each schedule against the baseline, and the one rules.choose_schedule adopts."""
    effects = [rules.schedule_effect(baseline, on) for on in rows]
    return effects, rules.choose_schedule(effects)


def _band_rule(baseline, rows):
    """Effects of each band against the baseline, and the one rules.choose_band adopts."""
    effects = [rules.band_effect(baseline, on) for on in rows]
    return effects, rules.choose_band(effects)


def lambda_study(design: Design) -> Study:
    """Both reference steps at every speed for every candidate λ, schedule off; adopts the smallest meeting the target."""
    return Study("lambda", list(LAMBDAS_S), [design.cases(Settings(lam)) for lam in LAMBDAS_S], _lambda_rule)


def schedule_study(design: Design, settings: Settings, baseline) -> Study:
    """Saturating Kp schedules (one per e2) on the nominal and varied plants, judged against ``baseline`` rows."""
    off_cal = design.calibration(settings.but(schedule=dict(SCHEDULE_OFF)))
    candidates = [saturating_schedule(design.speeds, off_cal, e2) for e2 in SCHEDULE_E2_KPA]
    cases = [design.cases(settings.but(schedule=s), PLANTS) for s in candidates]
    return Study("schedule", candidates, cases, _schedule_rule, baseline)


def band_study(design: Design, settings: Settings, baseline) -> Study:
    """Integrator bands on the nominal and varied plants, judged against ``baseline`` rows (no band)."""
    cases = [design.cases(settings.but(i_band_kPa=band), PLANTS) for band in I_BANDS_KPA]
    return Study("i_band", list(I_BANDS_KPA), cases, _band_rule, baseline)


def ff_error_study(design: Design, settings: Settings) -> Study:
    """The up step at every speed with the feedforward step scaled by 1 + error, one candidate per error."""
    cases = [design.cases(settings, ff_error=err, directions=("up",)) for err in FF_ERRORS]
    return Study("ff_error", list(FF_ERRORS), cases)
