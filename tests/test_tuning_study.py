"""Tune studies as data: a Study groups its rows per candidate by key; repeated steps; the physical limit."""

from dataclasses import replace

import numpy as np
import pytest

from ecuboost.tuning import limit, pipeline, rules, verify
from ecuboost.tuning.experiments import SimRig
from ecuboost.tuning.studies import SCHEDULE_OFF
from ecuboost.tuning.study import Key, Rows, Study
from ecuboost.tuning.sweep import Runner

from calibrations import controller_calibration
from steprows import step_row


def _fake_simulation(case):
    """A picklable stand-in for run_case: one row per step, overshoot from the case's calibration."""
    return [step_row(plant=case.plant, N_rpm=case.N_rpm, direction="up" if k % 2 == 0 else "down",
             repetition=k // 2 + 1, ff_error=case.ff_error, overshoot_kPa=case.cal["x"] + k)
            for k in range(case.steps)]


def test_a_study_groups_rows_per_candidate_and_passes_the_baseline_to_its_rule():
    def cases(x):
        """Two speeds, two plants, two steps each."""
        return [verify.Case(N, 140.0, 170.0, {"x": x}, plant=plant, steps=2)
                for plant in (verify.NOMINAL, "slow") for N in (3000.0, 4000.0)]

    baseline = Rows(row for case in cases(5.0) for row in _fake_simulation(case))

    def rule(base, rows):
        """Effects: the overshoot change of one key; adopt the candidate with the least."""
        change = [on.at(4000.0, "down", "slow").overshoot_kPa - base.at(4000.0, "down", "slow").overshoot_kPa
                  for on in rows]
        return change, int(np.argmin(change))

    with Runner(1) as runner:
        result = Study("x", [3.0, 1.0, 2.0], [cases(3.0), cases(1.0), cases(2.0)], rule, baseline,
                       simulate=_fake_simulation).run(runner)
    assert [len(rows) for rows in result.rows] == [8, 8, 8]
    assert result.effects == [-2.0, -4.0, -3.0] and result.adopted == 1 and result.chosen == 1.0
    assert result.chosen_rows().at(3000.0, "down", "slow").overshoot_kPa == 2.0
    assert result.rows[2][Key("slow", 3000.0, "up")].overshoot_kPa == 2.0
    assert len(result.all_rows()) == 24 and len(result.rows[0].select(plant="slow", direction="up")) == 2


@pytest.fixture(scope="module")
def tuned():
    """One tuned speed (3500 rpm) on the shipped plant and its calibration dict at λ = 1.3 s."""
    speed = pipeline.tune_speed(SimRig(verify.plant_parameters()), 3500.0)
    return speed, pipeline.calibration_dict(controller_calibration(), [speed], 1.3, SCHEDULE_OFF, "test", i_band_kPa=8.0)


def test_repeated_steps_give_one_row_per_step_and_the_first_is_the_single_step(tuned):
    speed, cal = tuned
    single, = verify.run_case(verify.Case(3500.0, speed.r0_kPa, speed.r1_kPa, cal))
    up, down = verify.run_case(verify.Case(3500.0, speed.r0_kPa, speed.r1_kPa, cal, steps=2))
    assert up == single
    assert (down.direction, down.repetition, down.r0_kPa, down.r1_kPa) == (
        "down", 1, speed.r1_kPa, speed.r0_kPa)
    assert np.isfinite(down.rise_s) and down.iae_kPa_s > 0


def test_the_physical_limit_holds_u_hi_until_the_reference_then_the_feedforward(tuned):
    speed, cal = tuned
    case = verify.Case(3500.0, speed.r0_kPa, speed.r1_kPa, cal)
    run, u_hi_s, u_ff = limit.limit_run(case)
    u_hi, Ts = cal["pid"]["u_hi"], cal["Ts"]
    assert u_hi_s > 0
    assert np.all(run["wg_dc"][run["t"] < u_hi_s - 1e-9] == u_hi)
    assert np.all(run["wg_dc"][run["t"] > u_hi_s + 1e-9] == pytest.approx(u_ff))
    assert np.all(run["p_ic"][run["t"] <= u_hi_s - 2 * Ts] < speed.r1_kPa)
    assert np.max(run["p_ic"][run["t"] <= u_hi_s + Ts]) >= speed.r1_kPa - 0.5
    ff = cal["feedforward"]      # bilinear map at (r1, N) by hand: along N, then along p_ref
    row = [np.interp(3500.0, ff["N"], column) for column in zip(*ff["duty"])]
    assert u_ff == pytest.approx(np.interp(speed.r1_kPa, ff["p_ref"], row))


def test_no_controller_rises_faster_than_the_physical_limit(tuned):
    speed, _ = tuned
    base = controller_calibration()
    limit_row = None
    for lam_s, band in ((0.5, None), (1.3, 8.0), (3.0, None)):
        cal = pipeline.calibration_dict(base, [speed], lam_s, SCHEDULE_OFF, "test", i_band_kPa=band)
        case = verify.Case(3500.0, speed.r0_kPa, speed.r1_kPa, cal)
        limit_row = limit_row or limit.limit_case(case)[0]
        own, = verify.run_case(case)
        assert own.rise_s >= limit_row.rise_s - 1.0 / verify.RATE_HZ
    ratios = limit.rise_ratios(Rows([limit_row]), Rows([own]))
    assert ratios == {3500.0: pytest.approx(own.rise_s / limit_row.rise_s)}


class _CountingRunner:
    """A runner that simulates every case with ``fake`` in this process and counts the cases."""

    def __init__(self, fake):
        self.fake, self.cases = fake, 0

    def map(self, fn, cases):
        """``fake`` of every case (``fn`` ignored)."""
        self.cases += len(cases)
        return [self.fake(case) for case in cases]


def _fake_adaptation(case):
    """Rows of repeated steps whose response depends on the case's adaptation, band and FF error: rate 0.25/s spoils
    the exact feedforward, settling over the exact one shrinks with the rate, band 4 kPa at rate 2/s rings at +5 %."""
    adaptation = case.cal.get("feedforward_adaptation")
    rows = []
    for k in range(case.steps):
        e, rep = case.ff_error, k // 2 + 1
        if adaptation is None:
            overshoot, settling, ringing = 1.0 + 20.0 * abs(e), 1.0 if e == 0.0 else 3.0, False
        else:
            rate, band = adaptation["rate_per_s"], adaptation["band_kPa"]
            exact = 2.5 if rate == 0.25 else 1.0
            overshoot = 1.0 + 10.0 * abs(e) / rate + 0.1 * (case.cal["pid"].get("i_band_kPa") == 10.0)
            settling = exact if e == 0.0 else exact + 2.5 * abs(e) / rate
            ringing = band == 4.0 and rate == 2.0 and e == 0.05
        rows.append(step_row(plant=case.plant, N_rpm=case.N_rpm, direction="up" if k % 2 == 0 else "down",
                     repetition=rep, ff_error=case.ff_error, overshoot_kPa=overshoot, rise_s=0.3,
                     settling_s=settling, oscillating=ringing, iae_kPa_s=overshoot))
    return rows


def test_the_adaptation_study_skips_only_runs_that_cannot_change_its_choice(tuned):
    from ecuboost.tuning import studies

    speed, _ = tuned
    design = studies.Design(controller_calibration(), [speed])
    settings = studies.Settings(1.3, i_band_kPa=8.0)
    off = Study("ff_error", [0], [studies._error_cases(design, settings)], simulate=_fake_adaptation).run(
        _CountingRunner(_fake_adaptation)).all_rows()
    full_runner, lazy_runner = _CountingRunner(_fake_adaptation), _CountingRunner(_fake_adaptation)
    full = studies.adaptation_study(design, settings, off, [8.0, 10.0]).run(full_runner)
    lazy = studies.run_adaptation_study(design, settings, off, [8.0, 10.0], lazy_runner)
    assert full.adopted is not None and lazy.adopted == full.adopted
    assert lazy.chosen == {"feedforward_adaptation": {"enabled": True, "rate_per_s": 2.0, "band_kPa": 2.0,
                                                      "limit_pct": 15.0}, "i_band_kPa": 8.0}
    run_in_full = [i for i, e in enumerate(lazy.effects) if e.met_all is not None]
    assert lazy.adopted in run_in_full and len(run_in_full) < len(full.candidates)
    for i, (a, b) in enumerate(zip(full.effects, lazy.effects)):
        not_run = () if i in run_in_full else rules.ALL_ERRORS_EFFECTS + (rules.TARGET_EFFECTS if a.exact_degraded
                                                                           else ())
        assert b == replace(a, **dict.fromkeys(not_run))
    assert sum(e.met is None for e in lazy.effects) == 4         # rate 0.25/s spoils the exact feedforward
    assert lazy.rows[lazy.adopted].rows == full.rows[full.adopted].rows
    assert lazy_runner.cases < full_runner.cases


def _fake_schedule(case):
    """One row per case: a schedule's kp_beta shortens the rise; on a varied plant the symmetric ones overshoot more,
    kp_beta 28 up only rings on the slow-sensor plant."""
    beta, neg = case.cal["gain_schedule"]["kp_beta"], case.cal["gain_schedule"].get("kp_beta_neg", 1.0)
    symmetric = beta == neg and beta > 1.0
    overshoot = 2.0 + (3.0 if symmetric and case.plant == verify.NOMINAL and beta > 20.0 else 0.0)
    overshoot += 1.0 if symmetric and case.plant != verify.NOMINAL else 0.0
    return [step_row(plant=case.plant, N_rpm=case.N_rpm, direction="up" if case.r1_kPa > case.r0_kPa else "down",
             repetition=1, ff_error=0.0, overshoot_kPa=overshoot, rise_s=0.5 / max(beta, 1.0) ** 0.1,
             settling_s=1.0, oscillating=beta == 28.0 and not symmetric and case.plant == "p_ic sensor lag 50 ms")]


def test_the_schedule_study_skips_only_runs_that_cannot_change_its_choice(tuned):
    from ecuboost.tuning import studies

    speed, _ = tuned
    design = studies.Design(controller_calibration(), [speed])
    settings = studies.Settings(1.3, i_band_kPa=8.0)
    off = Study("off", [0], [design.cases(settings, verify.PLANTS)]).run(_CountingRunner(_fake_schedule)).rows[0]
    full_runner, lazy_runner = _CountingRunner(_fake_schedule), _CountingRunner(_fake_schedule)
    full = studies.schedule_study(design, settings, off).run(full_runner)
    lazy = studies.run_schedule_study(design, settings, off, lazy_runner)
    assert full.adopted is not None and lazy.adopted == full.adopted
    assert not lazy.chosen["kp_beta"] == lazy.chosen["kp_beta_neg"] and lazy.chosen["kp_beta"] != 28.0
    nominal_only = [b.rise_gain is None for b in lazy.effects]
    assert any(nominal_only) and not all(nominal_only)
    for a, b, skipped in zip(full.effects, lazy.effects, nominal_only):
        if skipped:      # the nominal plant rules it out: its cost there bounds the one over every plant
            assert rules.schedule_ruled_out(b) and b.overshoot_cost_kPa <= a.overshoot_cost_kPa
            assert b == replace(a, **dict.fromkeys(rules.ALL_PLANTS_EFFECTS), overshoot_cost_kPa=b.overshoot_cost_kPa)
        else:
            assert b == a
    assert lazy.rows[lazy.adopted].rows == full.rows[full.adopted].rows
    assert lazy_runner.cases < full_runner.cases
