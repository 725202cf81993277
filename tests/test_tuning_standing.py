"""The standing-error study: its metrics on hand-made records, its cases, and seeded properties on the simulated engine."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from ecuboost.tuning import pipeline, standing, standing_study
from ecuboost.tuning.experiments import SimRig
from ecuboost.tuning.studies import SCHEDULE_OFF
from ecuboost.tuning.verify import plant_parameters

from calibrations import controller_calibration

T = np.arange(0.0, standing.HOLD_S, 1.0 / standing.RATE_HZ)
ADAPTATION = {"enabled": True, "rate_per_s": 2.0, "band_kPa": 5.0, "limit_pct": 15.0, "settle_s": 1.0,
              "band_rpm": 100.0}


def test_an_exponential_approach_settles_when_its_error_falls_inside_the_band():
    tau = 0.5
    m = standing.level_metrics(T, 180.0 - 10.0 * np.exp(-T / tau), 150.0, 180.0)
    tail = T >= T[-1] - standing.TAIL_S
    assert m["standing_kPa"] == pytest.approx(np.mean(10.0 * np.exp(-T[tail] / tau)), rel=1e-12)
    assert m["settling_s"] == pytest.approx(math.ceil(tau * math.log(10.0 / 2.0) * 100) / 100)   # 0.81 s
    assert m["overshoot_kPa"] == 0.0 and not m["oscillating"]
    assert m["rise_s"] == pytest.approx(tau * math.log(10.0 / 3.0), abs=0.011)   # starts at 67 %: 0 s to 90 %


def test_an_overshoot_and_a_standing_offset_are_measured_in_the_step_direction():
    y = 180.0 + 6.0 * np.exp(-T / 0.3) * (T > 0.2) - 3.0
    m = standing.level_metrics(T, y, 200.0, 180.0)      # a down step: overshoot is below the reference
    assert m["overshoot_kPa"] == pytest.approx(3.0)
    assert m["standing_kPa"] == pytest.approx(3.0, abs=1e-3) and math.isnan(m["settling_s"])


def test_a_sustained_oscillation_is_flagged():
    m = standing.level_metrics(T, 180.0 + 3.0 * np.sin(2 * np.pi * 1.5 * T), 150.0, 180.0)
    assert m["oscillating"] and math.isnan(m["settling_s"])


def test_the_map_scale_scales_every_duty_within_the_limits_and_off_keeps_the_hold_bands():
    cal = controller_calibration().updated({"feedforward_adaptation": ADAPTATION}).to_dict()
    scaled = standing.scaled_map(cal, 1.2, adaptation=False)
    expected = np.clip(np.asarray(cal["feedforward"]["duty"]) * 1.2, 0.0, 100.0)
    assert np.array_equal(np.asarray(scaled.ff_duty), expected)
    assert not scaled.adapt_enabled and scaled.adapt_band_rpm == 100.0 and scaled.adapt_settle_s == 1.0


def test_level_pairs_lie_inside_the_boost_range_with_its_margins():
    result = SimpleNamespace(boost_kPa=np.array([140.0, 140.0, 150.0, 170.0, 195.0, 220.0, 220.0]),
                             r0_kPa=165.0, r1_kPa=195.0)
    pairs = standing.level_pairs(result)
    assert pairs == [(152.0, 182.0), (165.0, 195.0), (178.0, 208.0)]     # margin 15 % of 80 kPa = 12 kPa
    narrow = SimpleNamespace(boost_kPa=np.array([126.0, 130.0, 140.0]), r0_kPa=129.0, r1_kPa=137.0)
    assert standing.level_pairs(narrow) == [(129.0, 137.0)]


@pytest.fixture(scope="module")
def tuned_4000():
    """The tune at 4000 rpm on the simulator: its speed result and the [integral] calibration with adaptation."""
    result = pipeline.tune_speed(SimRig(plant_parameters()), 4000.0)
    cal = pipeline.calibration_dict(controller_calibration(), [result], 1.3, SCHEDULE_OFF, "test", adaptation=ADAPTATION,
                                    integral=standing_study.integral_section([result]))
    return result, cal


def _last(case):
    """Rows of the last repetition of a level case."""
    return [row for row in standing.run_level_case(case) if row.repetition == case.repetitions]


def _random_cases(result, cal, seed, count):
    """``count`` seeded (pair, start, map scale 0.8 … 1.2) level cases at the speed of ``result``."""
    rng = np.random.default_rng(seed)
    pairs = standing.level_pairs(result)
    for _ in range(count):
        pair = pairs[rng.integers(len(pairs))]
        yield pair if rng.random() < 0.5 else pair[::-1], float(rng.uniform(0.8, 1.2))


@pytest.mark.parametrize("seed", [1, 2])
def test_after_learning_the_targets_hold_at_4000_rpm_and_adaptation_does_not_hurt(tuned_4000, seed):
    result, cal = tuned_4000
    for levels, scale in _random_cases(result, cal, seed, 1):
        on = _last(standing.LevelCase(result.N_rpm, levels, cal, scale, True))
        off = _last(standing.LevelCase(result.N_rpm, levels, cal, scale, False))
        for with_, without in zip(on, off):
            assert with_.overshoot_kPa <= standing_study.TARGETS["overshoot_kPa"], (scale, with_)
            assert with_.standing_kPa <= standing_study.TARGETS["standing_kPa"], (scale, with_)
            assert not with_.oscillating
            assert with_.standing_kPa <= without.standing_kPa + 0.05, (scale, with_, without)


def test_no_standing_error_is_held_while_the_duty_is_inside_its_limits(tuned_4000):
    """The integral has no dead zone: at any map error, a level held long enough ends on target."""
    result, cal = tuned_4000
    for levels, scale in _random_cases(result, cal, 7, 2):
        case = standing.LevelCase(result.N_rpm, levels, cal, scale, False, repetitions=1)
        rows = standing.run_level_case(case)
        assert all(row.standing_kPa <= 1.5 for row in rows), (scale, rows)


@pytest.mark.slow
@pytest.mark.parametrize("N_rpm", [
    pytest.param(2500.0, marks=pytest.mark.xfail(strict=True, reason="129.1 <-> 136.9 kPa: 0.43 kPa standing error "
                                                 "with adaptation against at most 0.29 kPa without (docs/tuning.md)")),
    3000.0, 3500.0, 4500.0, 5000.0, 5500.0])
def test_after_learning_the_response_is_that_of_no_map_error_and_never_the_worst_one(N_rpm):
    """Over seeded map errors 0.8 … 1.2 at every level pair and start: after five repetitions with the adaptation
    the response no longer depends on the map error, and its worst is no worse than the worst without adaptation."""
    result = pipeline.tune_speed(SimRig(plant_parameters()), N_rpm)
    cal = pipeline.calibration_dict(controller_calibration(), [result], 1.3, SCHEDULE_OFF, "test", adaptation=ADAPTATION,
                                    integral=standing_study.integral_section([result]))
    scales = np.random.default_rng(int(N_rpm)).uniform(0.8, 1.2, 4)
    for pair in standing.level_pairs(result):
        for levels in (pair, pair[::-1]):
            on = [_last(standing.LevelCase(N_rpm, levels, cal, float(s), True)) for s in scales]
            off = [_last(standing.LevelCase(N_rpm, levels, cal, float(s), False)) for s in scales]
            for key, tolerance in (("standing_kPa", 0.1), ("overshoot_kPa", 0.5)):
                for step in range(2):
                    learned = [getattr(rows[step], key) for rows in on]
                    assert np.ptp(learned) <= 0.3, (levels, key, learned)
                    assert max(learned) <= max(getattr(rows[step], key) for rows in off) + tolerance, (levels, key)
