"""The whole tune: experiments at every speed, λ selection, Kp schedule, verification and the calibration.

Order: identify every speed; the λ study (reference steps at every speed for each candidate λ);
the calibration at the requested λ (or, with ``lam_s=None``, the selected one); the Kp-schedule
study (schedule off against saturating schedules of section 4.2.1 for a few e2, each on the
nominal plant and the plant variations; adopted: the one that most reduces the overshoot beyond
the target without slowing the rise or adding oscillation); the integrator-band study (candidate
``pid.i_band_kPa`` against none, same plants; adopted by :func:`verify.choose_band`); the
feedforward-error study (4.2) with the final calibration; its overshoots on the plant variations.
"""

import time
from dataclasses import dataclass, field

from ecuboost.errors import ExperimentRejected
from ecuboost.tuning import pipeline, verify
from ecuboost.tuning.imc import design
from ecuboost.tuning.sweep import Runner

SCHEDULE_OFF = {"e1": verify.SCHEDULE_E1_KPA, "e2": verify.SCHEDULE_E2_KPA[1], "kp_beta": 1.0}
"""Kp schedule switched off (kp_beta = 1; e1, e2 then have no effect)."""
DEFAULT_LAMBDA_S = 1.3
"""λ used when the λ selection finds no candidate meeting the target (the thesis' simulation value) (s)."""


@dataclass
class TuneOutcome:
    """Results of a tune: per-speed results, λ (s), Kp schedule, calibration dict, verification and studies."""

    speeds: list
    lam_s: float
    schedule: dict
    calibration: dict
    nominal: list
    skipped: list = field(default_factory=list)
    plant_file: str = None
    studies: dict = field(default_factory=dict)
    timings_s: dict = field(default_factory=dict)
    i_band_kPa: float = None

    def gains(self):
        """Per-speed PidGains at the chosen λ, in speed order."""
        return [design(r.model["K"], r.model["zeta"], r.model["T"], self.lam_s, self.calibration["Ts"],
                       r.model["delay_s"]) for r in self.speeds]


def _notes(lam_s, schedule, speeds, i_band_kPa=None):
    """Provenance text for the calibration's ``notes``."""
    band = "none" if i_band_kPa is None else f"{i_band_kPa:g} kPa"
    return (f"ecuboost tune: IMC-PID (eq. 3.3) at lambda = {lam_s:g} s from duty steps at "
            f"{', '.join(f'{r.N_rpm:.0f}' for r in speeds)} rpm; Kp schedule kp_beta = {schedule['kp_beta']:g}; "
            f"integrator band {band}")


def _experiments(rig_factory, speeds_rpm, step_kPa, progress):
    """Per-speed results and the skipped (speed rpm, reason) pairs; raise if no speed could be tuned."""
    results, skipped = [], []
    for N in speeds_rpm:
        try:
            results.append(pipeline.tune_speed(rig_factory(), float(N), progress, step_kPa))
        except ExperimentRejected as exc:
            skipped.append((float(N), str(exc)))
            progress(f"{N:.0f} rpm skipped: {exc}")
    if not results:
        raise ExperimentRejected("no speed could be tuned: " + "; ".join(reason for _, reason in skipped))
    return results, skipped


def tune(rig_factory, speeds_rpm, lam_s, base_cal, plant_file=None, studies=True, workers=1, scheduler=None,
         progress=print, step_kPa=pipeline.STEP_KPA) -> TuneOutcome:
    """Run the tune on rigs from ``rig_factory()``; ``lam_s=None`` selects λ; verification on the simulator."""
    clock = time.perf_counter()
    results, skipped = _experiments(rig_factory, speeds_rpm, step_kPa, progress)
    timings = {"experiments": time.perf_counter() - clock}

    def cal_for(lam, schedule, i_band=None):
        """Calibration dict at λ = ``lam`` (s) with Kp ``schedule`` and integrator band ``i_band`` (kPa, None: off)."""
        return pipeline.calibration_dict(base_cal, results, lam, schedule, _notes(lam, schedule, results, i_band),
                                         i_band)

    def cases_for(cal, **kw):
        """One verification case per tuned speed with calibration dict ``cal``."""
        return verify.speed_cases(results, cal, plant_file, **kw)

    out = {}
    with Runner(workers, scheduler) as runner:
        def run(cases):
            """Metrics rows of ``cases``, in order, on this tune's workers."""
            return runner.map(verify.run_case, cases)

        if studies or lam_s is None:
            progress(f"lambda study: {len(verify.LAMBDAS_S)} candidates x {len(results)} speeds")
            rows = run([c for lam in verify.LAMBDAS_S for c in cases_for(cal_for(lam, SCHEDULE_OFF),
                                                                          label={"lam_s": lam})])
            out["lambda"] = {lam: [r for r in rows if r["lam_s"] == lam] for lam in verify.LAMBDAS_S}
            out["lambda_choice"] = verify.choose_lambda(out["lambda"])
            timings["lambda_study"] = time.perf_counter() - clock - sum(timings.values())
        if lam_s is None:
            lam_s = out["lambda_choice"] or DEFAULT_LAMBDA_S
        schedule, i_band = SCHEDULE_OFF, None
        nominal = run(cases_for(cal_for(lam_s, SCHEDULE_OFF)))
        if studies:
            progress("Kp schedule study")
            variations = list(verify.PLANT_VARIATIONS.values())

            def with_variations(cal, **kw):
                """Cases on the nominal plant, then on each plant variation, with ``cal``."""
                return [c for overrides in [()] + variations for c in cases_for(cal, overrides=overrides, **kw)]

            off_cal = cal_for(lam_s, SCHEDULE_OFF)
            candidates = [verify.saturating_schedule(results, off_cal, e2) for e2 in verify.SCHEDULE_E2_KPA]
            off_all = run(with_variations(off_cal))
            rows = run([c for i, sched in enumerate(candidates)
                        for c in with_variations(cal_for(lam_s, sched), label={"candidate": i})])
            on_all = [[r for r in rows if r["candidate"] == i] for i in range(len(candidates))]
            effects = [verify.schedule_effect(off_all, on) for on in on_all]
            chosen = verify.choose_schedule(effects)
            per_plant = len(verify.DIRECTIONS) * len(results)
            on_rows = [on[:per_plant] for on in on_all]
            out["schedule"] = {"off": nominal, "candidates": candidates, "rows": on_rows, "effects": effects,
                               "adopted": chosen}
            if chosen is not None:
                schedule, nominal = candidates[chosen], on_rows[chosen]
            final_all = on_all[chosen] if chosen is not None else off_all
            progress(f"integrator band study: {len(verify.I_BANDS_KPA)} candidates")
            rows = run([c for i, band in enumerate(verify.I_BANDS_KPA)
                        for c in with_variations(cal_for(lam_s, schedule, band), label={"band": i})])
            band_all = [[r for r in rows if r["band"] == i] for i in range(len(verify.I_BANDS_KPA))]
            band_effects = [verify.band_effect(final_all, on, per_plant) for on in band_all]
            band_choice = verify.choose_band(band_effects)
            out["i_band"] = {"off": final_all[:per_plant], "candidates": list(verify.I_BANDS_KPA),
                             "rows": [on[:per_plant] for on in band_all], "effects": band_effects,
                             "adopted": band_choice}
            if band_choice is not None:
                i_band, final_all = verify.I_BANDS_KPA[band_choice], band_all[band_choice]
                nominal = final_all[:per_plant]
            progress("feedforward error study")
            cal = cal_for(lam_s, schedule, i_band)
            out["ff_error"] = run([c for err in verify.FF_ERRORS
                                   for c in cases_for(cal, ff_error=err, directions=("up",))])
            out["variations"] = {name: final_all[(k + 1) * per_plant:(k + 2) * per_plant]
                                 for k, name in enumerate(verify.PLANT_VARIATIONS)}
            timings["studies"] = time.perf_counter() - clock - sum(timings.values())
    return TuneOutcome(results, lam_s, schedule, cal_for(lam_s, schedule, i_band), nominal, skipped, plant_file, out,
                       timings, i_band)
