"""The whole tune: experiments at every speed, the studies in order, the result the report renders.

Default: the calibration with [integral] and adaptation, plant variations, physical limit, standing-error study.
Exhaustive adds the λ, band, feedforward-error, adaptation, speed-band and Kp-schedule studies.
"""

import time
from dataclasses import dataclass, field

from ecuboost.errors import ExperimentRejected
from ecuboost.tuning import pipeline, standing_study, studies as plans
from ecuboost.tuning.imc import design
from ecuboost.tuning.study import Rows
from ecuboost.tuning.sweep import Runner
from ecuboost.tuning.verify import NOMINAL, PLANTS, run_traced

DEFAULT_LAMBDA_S = 1.3
"""λ used when the λ selection finds no candidate meeting the target (the thesis' simulation value) (s)."""


@dataclass
class TuneOutcome:
    """A tune's per-speed results, settings, calibration, rows, studies and timings (s)."""

    speeds: list
    settings: plans.Settings
    calibration: dict
    final: Rows
    skipped: list = field(default_factory=list)
    plant_file: str = None
    studies: dict = field(default_factory=dict)
    timings_s: dict = field(default_factory=dict)
    adapted: tuple = None
    """(without, with) adaptation: Rows of the final calibration on the FF-error cases (None without studies)."""
    traces: dict = field(default_factory=dict)
    """{N rpm: verify.TRACE_COLUMNS of the final calibration's up step on the nominal plant}, for the figures."""

    @property
    def lam_s(self):
        """λ (s)."""
        return self.settings.lam_s

    @property
    def schedule(self):
        """Kp schedule (e1, e2 kPa, kp_beta)."""
        return self.settings.schedule

    @property
    def i_band_kPa(self):
        """Integrator band (kPa or {N rpm: kPa}) or None."""
        return self.settings.i_band_kPa

    @property
    def adaptation(self):
        """[feedforward_adaptation] table or None."""
        return self.settings.adaptation

    @property
    def nominal(self) -> Rows:
        """Final rows on the nominal plant."""
        return self.final.select(plant=NOMINAL)

    def gains(self):
        """PidGains per speed."""
        return [design(r.model["K"], r.model["zeta"], r.model["T"], self.lam_s, self.calibration["Ts"],
                       delay_s=r.model["delay_s"]) for r in self.speeds]


def _experiments(rig_factory, speeds_rpm, step_kPa, progress):
    """(per-speed results, skipped (rpm, reason)); raise if none tuned."""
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


class _Final:
    """The final verification: rows of the latest settings and their up-step traces."""

    def __init__(self):
        self.settings, self.traces = None, {}

    def rows(self, tuning, settings, plants, runner) -> Rows:
        """Rows of ``settings`` on ``plants``, keeping the nominal up traces."""
        cases = tuning.cases(settings, plants)
        results = runner.map(run_traced, cases)
        self.settings = settings
        self.traces = {case.N_rpm: trace for case, (_, trace) in zip(cases, results)
                       if case.plant == NOMINAL and case.r1_kPa > case.r0_kPa}
        return Rows(row for rows, _ in results for row in rows)

    def traces_of(self, tuning, settings, runner) -> dict:
        """{N rpm: TRACE_COLUMNS} of the nominal up steps, run if not kept."""
        if self.settings != settings:
            self.rows(tuning, settings, None, runner)
        return self.traces


class _Timer:
    """Wall time (s) per phase."""

    def __init__(self):
        self.timings, self.last = {}, time.perf_counter()

    def lap(self, name):
        """Record the time since the last lap as ``name``."""
        now = time.perf_counter()
        self.timings[name], self.last = now - self.last, now


def _adaptation(tuning, settings, done, runner, progress):
    """Adaptation study, then per-speed bands where it misses: (settings, rows without, with)."""
    bands = plans.adaptation_bands(done["i_band"])
    progress(f"feedforward adaptation study: {len(plans.ADAPTATIONS)} candidates x {len(bands)} bands")
    study = done["adaptation"] = plans.run_adaptation_study(tuning, settings, done["ff_error"].all_rows(), bands,
                                                            runner)
    off, on = study.baseline, study.chosen_rows()
    if study.chosen is None:
        return settings, (off, on)
    settings = settings.but(adaptation=study.chosen["feedforward_adaptation"], i_band_kPa=study.chosen["i_band_kPa"])
    missing = plans.missing_speeds(tuning, on, off)
    if missing and settings.i_band_kPa is not None and settings.i_band_kPa > min(plans.I_BANDS_KPA):
        progress(f"integrator band per speed at {', '.join(f'{N:.0f}' for N in missing)} rpm")
        per_speed = done["speed_band"] = plans.run_speed_band_study(tuning, settings, missing, runner)
        if per_speed.adopted:
            settings = settings.but(i_band_kPa=plans.per_speed_band(tuning, settings.i_band_kPa, per_speed))
            off = plans.with_speeds(off, per_speed, lambda k: k + 1)
            on = plans.with_speeds(on, per_speed, lambda k: k)
    return settings, (off, on)


def _standing(tuning, candidates, names, *, done, runner, progress, exhaustive):
    """Adopted settings of the standing-error study."""
    progress(f"standing-error study: {', '.join(names)}" + (" (every map scale)" if exhaustive else ""))
    study = done["standing"] = standing_study.StandingResult(
        names, [standing_study.run(tuning, c, runner, exhaustive) for c in candidates])
    return candidates[study.adopted]


def _integral(settings, speeds):
    """``settings`` with [integral] (no band) and the adaptation's hold keys."""
    adaptation = {**(settings.adaptation or standing_study.DEFAULT_ADAPTATION), **standing_study.ADAPTATION}
    return settings.but(integral=standing_study.integral_section(speeds), i_band_kPa=None, adaptation=adaptation)


def _exhaustive(tuning, settings, final, *, done, runner, progress, verified):
    """(settings, final rows, adapted rows) of the exhaustive studies."""
    progress(f"integrator band study: {len(plans.I_BANDS_KPA)} candidates")
    done["i_band"] = plans.band_study(tuning, settings, final).run(runner)
    if done["i_band"].adopted is not None:
        settings, final = settings.but(i_band_kPa=done["i_band"].chosen), done["i_band"].chosen_rows()
    progress(f"feedforward error study: {len(plans.FF_ERRORS)} errors x {plans.REPETITIONS} repetitions")
    done["ff_error"] = plans.ff_error_study(tuning, settings).run(runner)
    settings, adapted = _adaptation(tuning, settings, done, runner, progress)
    final = verified.rows(tuning, settings, PLANTS, runner)
    progress("Kp schedule study")
    done["schedule"] = plans.run_schedule_study(tuning, settings, final, runner)
    if done["schedule"].adopted is not None:
        settings, final = settings.but(schedule=done["schedule"].chosen), done["schedule"].chosen_rows()
    adopted = _standing(tuning, [settings, _integral(settings, tuning.speeds)], ["integrator band", "[integral]"],
                        done=done, runner=runner, progress=progress, exhaustive=True)
    if adopted is not settings:
        settings, final = adopted, verified.rows(tuning, adopted, PLANTS, runner)
    return settings, final, adapted


def tune(rig_factory, *, speeds_rpm, lam_s, base_cal, plant_file=None, studies=True, workers=1, scheduler=None,
         progress=print, step_kPa=pipeline.STEP_KPA, exhaustive=False) -> TuneOutcome:
    """Run the tune on rigs from ``rig_factory()``, verified on the simulator; ``lam_s=None`` selects λ."""
    timer = _Timer()
    results, skipped = _experiments(rig_factory, speeds_rpm, step_kPa, progress)
    timer.lap("experiments")
    tuning = plans.Design(base_cal, results, plant_file)
    done, adapted, verified = {}, None, _Final()
    with Runner(workers, scheduler) as runner:
        if (studies and exhaustive) or lam_s is None:
            progress(f"lambda study: {len(plans.LAMBDAS_S)} candidates x {len(results)} speeds")
            done["lambda"] = plans.lambda_study(tuning).run(runner)
            timer.lap("lambda_study")
        settings = plans.Settings(lam_s if lam_s is not None else done["lambda"].chosen or DEFAULT_LAMBDA_S)
        if studies and exhaustive:
            final = verified.rows(tuning, settings, PLANTS, runner)
            progress("physical limit of the up steps")
            done["limit"] = plans.limit_study(tuning, settings).run(runner)
            settings, final, adapted = _exhaustive(tuning, settings, final, done=done, runner=runner,
                                                     progress=progress, verified=verified)
        else:
            settings = _integral(settings, results)
            final = verified.rows(tuning, settings, PLANTS if studies else None, runner)
            if studies:
                progress("physical limit of the up steps")
                done["limit"] = plans.limit_study(tuning, settings).run(runner)
                _standing(tuning, [settings], ["[integral]"], done=done, runner=runner, progress=progress,
                          exhaustive=False)
        timer.lap("studies")
        traces = verified.traces_of(tuning, settings, runner)
    return TuneOutcome(results, settings, tuning.calibration(settings), final, skipped, plant_file, done,
                       timer.timings, adapted, traces)
