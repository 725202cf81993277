"""Selection rules of the verification studies, on hand-made metric rows."""

import math
from dataclasses import replace

import pytest

from ecuboost.tuning import rules, studies, verify
from ecuboost.tuning.pipeline import SpeedResult
from ecuboost.tuning.study import Rows, StudyResult

from calibrations import controller_calibration
from steprows import step_row


def _row(N, overshoot, rise=0.3, settling=2.0, oscillating=False, ff_error=0.0, direction="up",
         plant=verify.NOMINAL):
    """A StepRow as run_case returns it, of the fields the rules read."""
    return step_row(plant=plant, N_rpm=N, direction=direction, repetition=1, overshoot_kPa=overshoot,
            rise_s=rise, settling_s=settling, oscillating=oscillating, ff_error=ff_error)


def test_lambda_is_the_smallest_meeting_target_minus_margin():
    rows = {0.5: [_row(3000, 6.0), _row(5000, 3.0)],
            1.0: [_row(3000, 4.2), _row(5000, 2.0)],   # 4.2 > 5 - 1: fails the margin
            1.7: [_row(3000, 3.9), _row(5000, 1.0)],
            3.0: [_row(3000, 2.0), _row(5000, 0.5)]}
    assert rules.choose_lambda(rows) == 1.7
    rows[1.7][1] = replace(rows[1.7][1], oscillating=True)
    assert rules.choose_lambda(rows) == 3.0
    assert rules.choose_lambda({1.0: [_row(3000, 9.0)]}) is None


def test_schedule_choice_cuts_the_up_rise_without_more_overshoot():
    off = Rows([_row(3000, 4.0, rise=0.40), _row(3000, 3.0, rise=0.30, direction="down"),
                _row(3000, 8.0, rise=0.50, plant="slow")])
    up_faster = Rows([_row(3000, 4.0, rise=0.30), _row(3000, 3.0, rise=0.30, direction="down"),
                      _row(3000, 8.0, rise=0.50, plant="slow")])
    faster_still = Rows([_row(3000, 4.0, rise=0.20), _row(3000, 2.5, rise=0.30, direction="down"),
                         _row(3000, 8.0, rise=0.45, plant="slow")])
    faster_but_higher = Rows([_row(3000, 4.5, rise=0.10), _row(3000, 3.0, rise=0.30, direction="down"),
                              _row(3000, 8.0, rise=0.50, plant="slow")])   # below the target, but more than 4
    worse_on_varied_plant = Rows([_row(3000, 4.0, rise=0.20), _row(3000, 3.0, rise=0.30, direction="down"),
                                  _row(3000, 8.5, rise=0.40, plant="slow")])
    only_down_faster = Rows([_row(3000, 4.0, rise=0.40), _row(3000, 2.0, rise=0.10, direction="down"),
                             _row(3000, 8.0, rise=0.50, plant="slow")])
    effects = [rules.schedule_effect(off, on)
               for on in (up_faster, faster_still, worse_on_varied_plant, only_down_faster, faster_but_higher)]
    assert effects[0].up_rise_gain == pytest.approx(0.25)                  # nominal up steps only
    assert effects[0].rise_gain == pytest.approx(0.25 / 3)                 # every step on every plant
    assert effects[1].excess_change_kPa == 0.0 and effects[1].overshoot_cost_kPa == 0.0
    assert effects[2].overshoot_cost_kPa == pytest.approx(0.5)             # the slow plant's worst step
    assert effects[4].overshoot_cost_kPa == pytest.approx(0.5) and effects[4].excess_change_kPa == 0.0
    assert rules.choose_schedule(effects) == 1                                # the largest up-step gain
    assert rules.choose_schedule([effects[0], effects[2], effects[3]]) == 0
    assert rules.choose_schedule(effects[2:]) is None                         # more overshoot; no up-step gain
    ringing = Rows([_row(3000, 4.0, rise=0.30, oscillating=True), _row(3000, 3.0, rise=0.30, direction="down"),
                    _row(3000, 8.0, rise=0.50, plant="slow")])
    assert rules.choose_schedule([rules.schedule_effect(off, ringing)]) is None


def _adapt_row(N, error, repetition, overshoot, settling, direction="up", oscillating=False):
    """A metrics row of the FF-error / adaptation studies."""
    return replace(_row(N, overshoot, settling=settling, ff_error=error, direction=direction, oscillating=oscillating),
                   repetition=repetition, iae_kPa_s=overshoot)


def test_adaptation_target_and_choice():
    # without adaptation: exact FF settles in 1.0 s; +20 % overshoots 9 kPa every time
    off = Rows([_adapt_row(3000, e, rep, 2.0 if e == 0 else 9.0, 1.0 if e == 0 else 3.0)
                for e in (0.0, 0.2) for rep in (1, 2)])
    learns = Rows([_adapt_row(3000, 0.0, 1, 2.0, 1.0), _adapt_row(3000, 0.0, 2, 2.5, 1.2),
                   _adapt_row(3000, 0.2, 1, 9.0, 3.0), _adapt_row(3000, 0.2, 2, 5.5, 1.5)])
    too_slow = Rows([_adapt_row(3000, 0.0, 1, 2.0, 1.0), _adapt_row(3000, 0.0, 2, 2.0, 1.0),
                     _adapt_row(3000, 0.2, 1, 9.0, 3.0), _adapt_row(3000, 0.2, 2, 5.5, 1.6)])   # 1.6 > 1.5 x 1.0
    spoils_exact = Rows([_adapt_row(3000, 0.0, 1, 4.5, 1.0), _adapt_row(3000, 0.0, 2, 2.0, 1.0),
                         _adapt_row(3000, 0.2, 1, 9.0, 3.0), _adapt_row(3000, 0.2, 2, 5.0, 1.0)])  # 4.5 > 2 + 2
    effects = [rules.adaptation_effect(off, on, 2, (0.2,)) for on in (learns, too_slow, spoils_exact)]
    assert [(e.met, e.met_off, e.met_all, e.met_all_off) for e in effects[:2]] == [(1, 0, 2, 1),
                                                                                              (0, 0, 1, 1)]
    assert effects[2].exact_degraded == 1 and effects[0].exact_degraded == 0
    assert effects[0].worst_kPa == 5.5 and effects[0].worst_off_kPa == 9.0
    assert rules.choose_adaptation(effects) == 0
    assert rules.choose_adaptation(effects[1:]) is None
    creeping = Rows([replace(row, oscillating=row.ff_error == 0.0 and row.repetition == 2) for row in off])
    assert not rules.reachable(creeping, learns.at(3000, "up", repetition=2, ff_error=0.2))
    unreachable = rules.adaptation_effect(creeping, learns, 2, (0.2,))
    assert (unreachable.met, unreachable.steps, unreachable.oscillating) == (0, 0, 0)
    assert not rules.adapted_ok(_adapt_row(3000, 0.2, 2, 6.5, 1.0), off.at(3000, "up", repetition=2))
    assert not rules.adapted_ok(_adapt_row(3000, 0.2, 2, 1.0, math.nan), off.at(3000, "up", repetition=2))


def _speed_rows(N, settling_up, creeping=False, errors=(-0.2, 0.0, 0.2)):
    """Rows of one speed at the first and the last repetition: up steps settle in ``settling_up`` (s) (exact FF: 1 s), down in 1 s;
    ``creeping``: the exact-FF up step still moving at the end (flagged oscillating)."""
    return [_adapt_row(N, e, rep, 1.0, (1.0 if e == 0.0 else settling_up) if d == "up" else 1.0, d,
                       oscillating=creeping and e == 0.0 and d == "up")
            for e in errors for rep in (1, studies.REPETITIONS) for d in ("up", "down")]


def test_speed_band_rule_adopts_per_speed_the_widest_band_meeting_the_target():
    # candidates in pairs (with adaptation, without) from the narrowest band to the widest, two speeds
    narrow_on = Rows(_speed_rows(2500, 1.2) + _speed_rows(3000, 1.2))
    middle_on = Rows(_speed_rows(2500, 1.4) + _speed_rows(3000, 1.9))       # 1.9 > 1.5 x 1.0 at 3000
    wide_on = Rows(_speed_rows(2500, 1.3, creeping=True) + _speed_rows(3000, 1.9))
    off = Rows(_speed_rows(2500, 3.0) + _speed_rows(3000, 3.0))
    wide_off = Rows(_speed_rows(2500, 3.0, creeping=True) + _speed_rows(3000, 3.0))
    effects, adopted = studies._speed_band_rule(None, [narrow_on, off, middle_on, off, wide_on, wide_off])
    assert adopted == {2500: 2, 3000: 0}
    assert effects[1] is None and effects[2][3000].met == 4 and effects[2][3000].steps == 6
    assert not effects[4][2500].reachable          # the exact step misses the target without adaptation too
    assert studies.missing_speeds(studies.Design(None, [SpeedResult(N, None, None, (), 0, 0) for N in (2500, 3000)]),
                                  wide_on, wide_off) == [2500, 3000]
    result = StudyResult("speed_band", [{"i_band_kPa": b} for b in (3.0, 3.0, 6.0, 6.0, 10.0, 10.0)],
                                 [narrow_on, off, middle_on, off, wide_on, wide_off], effects=effects, adopted=adopted)
    speeds = [SpeedResult(N, None, None, (), 0, 0) for N in (2500, 3000, 3500)]
    assert studies.per_speed_band(studies.Design(None, speeds), 10.0, result) == {2500: 6.0, 3000: 3.0, 3500: 10.0}
    merged = studies.with_speeds(Rows(_speed_rows(2500, 5.0) + _speed_rows(3500, 5.0)), result, lambda k: k)
    last = studies.REPETITIONS
    assert merged.at(2500, "up", repetition=last, ff_error=0.2).settling_s == 1.4
    assert merged.at(3500, "up", repetition=last, ff_error=0.2).settling_s == 5.0
    assert studies.band_text({2500: 4.0, 3000: 10.0, 3500: 10.0}) == "10 kPa (4 kPa at 2500 rpm)"
    assert studies.band_text(8.0) == "8 kPa" and studies.band_text(None) == "none"


def test_saturating_schedule_makes_P_alone_reach_u_hi_at_e2():
    cal = controller_calibration().to_dict()
    cal["pid"]["Kp"] = {"N": [2500.0, 4500.0], "value": [0.5, 0.25]}
    results = [SpeedResult(N, None, None, (0, 100), 130.0, 160.0) for N in (2500.0, 4500.0)]
    sched = studies.saturating_schedule(results, cal, 15.0)
    # fixture map: FF(160 kPa) = 55 % at 2500 rpm, 40 % at 4500 rpm; needed kp_beta = 45/(0.5*15), 60/(0.25*15)
    assert sched == {"e1": studies.SCHEDULE_E1_KPA, "e2": 15.0, "kp_beta": 16.0}
    assert sched["kp_beta"] * 0.25 * 15.0 >= 100.0 - 40.0


def test_ff_error_limits_find_the_first_degraded_error_each_side():
    nominal = Rows([_row(3000, 5.0, settling=1.0)])
    rows = [_row(3000, 5.5, ff_error=0.05), _row(3000, 7.5, ff_error=0.10), _row(3000, 9.0, ff_error=0.20),
            _row(3000, 4.0, settling=1.5, ff_error=-0.05), _row(3000, 3.0, settling=2.5, ff_error=-0.10),
            _row(3000, 2.0, settling=math.nan, ff_error=-0.20)]
    errors = [row.ff_error for row in rows]
    assert rules.ff_error_limits(errors, Rows(rows), nominal) == {(3000, "up"): (-0.10, 0.10)}


def test_speed_cases_step_up_and_back_down():
    result = SpeedResult(3000.0, None, None, (0, 100), 140.0, 170.0)
    up, down = verify.speed_cases([result], {"x": 1})
    assert (up.r0_kPa, up.r1_kPa, up.plant, up.levels_kPa) == (140.0, 170.0, verify.NOMINAL, [140.0, 170.0])
    assert (down.r0_kPa, down.r1_kPa) == (170.0, 140.0)
    repeated = verify.speed_cases([result], {"x": 1}, plants={"slow": (("actuator.delay_s", 0.2),)}, steps=4)
    assert repeated[0].levels_kPa == [140.0, 170.0, 140.0, 170.0, 140.0] and repeated[0].plant == "slow"
    assert repeated[0].sim_s == verify.WARMUP_S + verify.PRE_S + 4 * verify.POST_S
    rows = Rows([_row(3000.0, 1.0), _row(3000.0, 2.0, direction="down"), _row(3000.0, 3.0, plant="slow")])
    assert rows.at(3000.0, "down").overshoot_kPa == 2.0
    assert rows.at(3000.0, "up", plant="slow").overshoot_kPa == 3.0
    assert [r.overshoot_kPa for r in rows.select(direction="up")] == [1.0, 3.0]


def _band_row(N, overshoot, rise, direction="up", settling=1.0, iae=10.0, oscillating=False):
    """A metrics row for the band rules (with IAE)."""
    return replace(_row(N, overshoot, rise=rise, settling=settling, oscillating=oscillating, direction=direction),
                   iae_kPa_s=iae)


def test_band_choice_meets_the_target_first_then_least_excess_and_iae_and_refuses_unsettled_or_slow():
    off = Rows([_band_row(3000, 8.0, 0.40), _band_row(3000, 6.0, 0.30, "down")])
    meets = Rows([_band_row(3000, 4.0, 0.41, iae=9.0), _band_row(3000, 3.0, 0.36, "down", iae=8.0)])
    meets_lower_iae = Rows([_band_row(3000, 4.5, 0.41, iae=7.0), _band_row(3000, 3.0, 0.36, "down", iae=7.0)])
    misses = Rows([_band_row(3000, 5.5, 0.40), _band_row(3000, 2.0, 0.30, "down")])   # less excess (0.5) but misses
    unsettled = Rows([_band_row(3000, 1.0, 0.40, settling=math.nan), _band_row(3000, 1.0, 0.30, "down")])
    slow = Rows([_band_row(3000, 1.0, 0.43), _band_row(3000, 1.0, 0.30, "down")])    # up rise 7.5 % longer
    effects = [rules.band_effect(off, on) for on in (misses, meets, meets_lower_iae, unsettled, slow)]
    assert [e.meets_target for e in effects] == [False, True, True, True, True]
    assert effects[0].excess_kPa == pytest.approx(0.5) and effects[1].excess_change_kPa == pytest.approx(-4.0)
    assert effects[3].unsettled == 1
    assert effects[4].up_rise_gain == pytest.approx(-0.075)
    assert effects[1].rise_gain == pytest.approx(1 - (0.41 / 0.40 + 0.36 / 0.30) / 2)
    assert rules.choose_band(effects) == 2          # both meet, same excess (0), lower IAE
    assert rules.choose_band(effects[:2]) == 1      # meeting the target beats a smaller excess
    assert rules.choose_band([effects[0]]) == 0     # nothing meets: the least excess still improves
    assert rules.choose_band(effects[3:]) is None   # unsettled or too slow: no band
    assert rules.choose_band([rules.band_effect(off, off)]) is None   # no improvement: no band
