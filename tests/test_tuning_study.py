"""Tune studies as data: a Study groups its rows per candidate by key; repeated steps; the physical limit."""

import numpy as np
import pytest

from ecuboost.tuning import limit, pipeline, verify
from ecuboost.tuning.experiments import SimRig
from ecuboost.tuning.studies import SCHEDULE_OFF
from ecuboost.tuning.study import Key, Rows, Study
from ecuboost.tuning.sweep import Runner

from calibrations import controller_calibration


def _fake_simulation(case):
    """A picklable stand-in for run_case: one row per step, overshoot from the case's calibration."""
    return [{"plant": case.plant, "N_rpm": case.N_rpm, "direction": "up" if k % 2 == 0 else "down",
             "repetition": k // 2 + 1, "ff_error": case.ff_error, "overshoot_kPa": case.cal["x"] + k}
            for k in range(case.steps)]


def test_a_study_groups_rows_per_candidate_and_passes_the_baseline_to_its_rule():
    def cases(x):
        """Two speeds, two plants, two steps each."""
        return [verify.Case(N, 140.0, 170.0, {"x": x}, plant=plant, steps=2)
                for plant in (verify.NOMINAL, "slow") for N in (3000.0, 4000.0)]

    baseline = Rows(row for case in cases(5.0) for row in _fake_simulation(case))

    def rule(base, rows):
        """Effects: the overshoot change of one key; adopt the candidate with the least."""
        change = [on.at(4000.0, "down", "slow")["overshoot_kPa"] - base.at(4000.0, "down", "slow")["overshoot_kPa"]
                  for on in rows]
        return change, int(np.argmin(change))

    with Runner(1) as runner:
        result = Study("x", [3.0, 1.0, 2.0], [cases(3.0), cases(1.0), cases(2.0)], rule, baseline,
                       simulate=_fake_simulation).run(runner)
    assert [len(rows) for rows in result.rows] == [8, 8, 8]
    assert result.effects == [-2.0, -4.0, -3.0] and result.adopted == 1 and result.chosen == 1.0
    assert result.chosen_rows().at(3000.0, "down", "slow")["overshoot_kPa"] == 2.0
    assert result.rows[2][Key("slow", 3000.0, "up")]["overshoot_kPa"] == 2.0
    assert len(result.all_rows()) == 24 and len(result.rows[0].select(plant="slow", direction="up")) == 2


@pytest.fixture(scope="module")
def tuned():
    """One tuned speed (3500 rpm) on the shipped plant and its calibration dict at λ = 1.3 s."""
    speed = pipeline.tune_speed(SimRig(verify.plant_parameters()), 3500.0)
    return speed, pipeline.calibration_dict(controller_calibration(), [speed], 1.3, SCHEDULE_OFF, "test", 8.0)


def test_repeated_steps_give_one_row_per_step_and_the_first_is_the_single_step(tuned):
    speed, cal = tuned
    single, = verify.run_case(verify.Case(3500.0, speed.r0_kPa, speed.r1_kPa, cal))
    up, down = verify.run_case(verify.Case(3500.0, speed.r0_kPa, speed.r1_kPa, cal, steps=2))
    assert up == single
    assert (down["direction"], down["repetition"], down["r0_kPa"], down["r1_kPa"]) == (
        "down", 1, speed.r1_kPa, speed.r0_kPa)
    assert np.isfinite(down["rise_s"]) and down["iae_kPa_s"] > 0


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
        cal = pipeline.calibration_dict(base, [speed], lam_s, SCHEDULE_OFF, "test", band)
        case = verify.Case(3500.0, speed.r0_kPa, speed.r1_kPa, cal)
        limit_row = limit_row or limit.limit_case(case)[0]
        own, = verify.run_case(case)
        assert own["rise_s"] >= limit_row["rise_s"] - 1.0 / verify.RATE_HZ
    ratios = limit.rise_ratios(Rows([limit_row]), Rows([own]))
    assert ratios == {3500.0: pytest.approx(own["rise_s"] / limit_row["rise_s"])}
