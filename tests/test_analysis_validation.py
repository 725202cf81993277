"""Validation fitted to the record: time split, blocked cross-validation for short records, held-out records."""

import json

import numpy as np
import pytest
import synthetic

from ecuboost.analysis import extend, loading, submodels, validation
from ecuboost.analysis.effects import EFFECTS, Finding
from ecuboost.analysis.selection import Selector, heldout_residual, judge, refit_accepted, refit_one, refit_pair
from ecuboost.analysis.model import nominal_model
from ecuboost.cli import main
from ecuboost.measured import write_measured
from oracles import ORACLES

DELAY = {"transport_delay": {"delay_s": 0.25}}


def test_blocked_folds_are_contiguous_blocks_that_cover_the_record_once():
    t = np.arange(0.0, 7.0, 0.05)
    scheme = validation.blocked_folds(t, np.ones(t.size, dtype=bool))
    held = np.sum([h for _, h in scheme.folds], axis=0)
    assert len(scheme.folds) == validation.FOLDS and np.all(held == 1)
    for train, heldout in scheme.folds:
        assert not np.any(train & heldout)
        starts = np.flatnonzero(np.diff(heldout.astype(int)) == 1)
        assert heldout.sum() * 0.05 >= validation.FOLD_BLOCK_S - 1e-9 and starts.size <= 1


def test_a_record_shorter_than_the_time_split_is_cross_validated_and_the_effect_found():
    cols, _ = synthetic.generate(21, effects=DELAY, duration_s=10.0, fs_hz=50.0)
    analysis = extend.analyse(loading.prepare(cols, "short"))
    assert analysis.scheme.name == "blocked cross-validation"
    found = {f.name: f for f in analysis.findings if f.supported}
    assert set(found) == {"transport_delay"}, {n: f.parameters for n, f in found.items()}
    assert abs(found["transport_delay"].parameters["delay_s"] - 0.25) <= 0.02
    assert found["transport_delay"].gain["heldout"]["scheme"].startswith("blocked cross-validation")


STEP_TIMES_S = (2.0, 3.5, 5.0, 7.2)
"""Duty steps of the stepped record; a ramp follows from 8.5 s (not a step)."""


def stepped_duty(t):
    """Holds at 30, 70, 15, 55, 85 % with steps at STEP_TIMES_S, then a ramp down to 40 % from 8.5 s."""
    duty = np.select([t < s for s in STEP_TIMES_S], [30.0, 70.0, 15.0, 55.0], 85.0)
    return np.where(t >= 8.5, 85.0 - 45.0 * (t - 8.5) / (t[-1] - 8.5), duty)


def test_a_short_record_with_steps_is_validated_leave_one_step_out_with_folds_at_the_steps():
    t = np.arange(500) / 50.0
    data = loading.prepare({"t": t, "wg_dc": stepped_duty(t), "p_wg": np.zeros(t.size)}, "steps")
    scheme = validation.choose(data)
    assert scheme.name == "leave-one-step-out" and scheme.refit
    bounds = [0.0, *STEP_TIMES_S, np.inf]  # the stretch before the first step is a fold of its own
    assert len(scheme.folds) == len(STEP_TIMES_S) + 1
    for (train, heldout), start, end in zip(scheme.folds, bounds[:-1], bounds[1:]):
        expected = (t >= start - 1e-9) & (t < end - 1e-9)
        np.testing.assert_array_equal(heldout, expected)
        np.testing.assert_array_equal(train, ~expected)
    assert scheme.heldout.all()


def test_a_short_stepped_record_reports_leave_one_step_out_figures_and_finds_the_effect():
    t = np.arange(500) / 50.0
    cols, _ = synthetic.generate(24, effects=DELAY, duration_s=10.0, fs_hz=50.0, duty_pct=stepped_duty(t))
    data = loading.prepare(cols, "stepped")
    analysis = extend.analyse(data)
    assert analysis.scheme.name == "leave-one-step-out"
    found = {f.name: f for f in analysis.findings if f.supported}
    assert set(found) == {"transport_delay"}, {n: f.parameters for n, f in found.items()}
    assert abs(found["transport_delay"].parameters["delay_s"] - 0.25) <= 0.02
    heldout = found["transport_delay"].gain["heldout"]
    assert heldout["scheme"].startswith("leave-one-step-out (5 folds")
    assert heldout["samples"] == cols["t"].size  # every sample is held out once
    pressure = analysis.submodels["pressure"]
    start = pressure.fit_free(analysis.fitted)  # the model the first effect is judged against
    # each step's response predicted, before and after, by models fitted without it (the folds pooled): the
    # nominal with its free parameter u_max refitted, and the delay re-estimated
    t, bounds = cols["t"], [0.0, *STEP_TIMES_S, np.inf]
    r0, r1 = np.empty(t.size), np.empty(t.size)
    for lo, hi in zip(bounds[:-1], bounds[1:]):
        held = (t >= lo - 1e-9) & (t < hi - 1e-9)
        fold = pressure.view(~held, held)
        r0[held] = (cols["p_wg"] - submodels.predict_pressure(fold.fit_free(start), cols))[held]
        refit = EFFECTS["transport_delay"].estimate(fold, start).after
        r1[held] = (cols["p_wg"] - submodels.predict_pressure(refit, cols))[held]
    assert heldout["before"] == pytest.approx(float(np.mean(r0 ** 2)), rel=1e-9)
    assert heldout["after"] == pytest.approx(float(np.mean(r1 ** 2)), rel=1e-9)


def test_ramps_and_small_moves_are_not_steps():
    t = np.arange(400) / 40.0
    ramp = 20.0 + 6.0 * t  # 0.15 % per sample: one long creep, no hold-to-hold step
    assert validation.steps(t, ramp, 5.0, 0.5) == []
    small = np.where(t < 5.0, 40.0, 43.0)  # 3 %: under the smallest step
    assert validation.steps(t, small, 5.0, 0.5) == []
    assert validation.steps(t, np.where(t < 5.0, 40.0, 60.0), 5.0, 0.5) == [200]
    # three steps, but ramps take half of the record: not a step test, so blocked folds
    t = np.arange(500) / 50.0
    duty = np.select([t < 1.0, t < 2.0, t < 3.0, t < 4.5], [30.0, 70.0, 15.0, 55.0], 55.0 - 9.0 * (t - 4.5))
    data = loading.prepare({"t": t, "wg_dc": duty, "p_wg": np.zeros(t.size)}, "ramps")
    assert len(validation.record_steps(data)[1]) == 3
    assert validation.choose(data).name == "blocked cross-validation"


def test_a_five_second_clean_record_gives_no_effect():
    cols, _ = synthetic.generate(22, effects={}, duration_s=5.0, fs_hz=80.0)
    analysis = extend.analyse(loading.prepare(cols, "five"))
    assert not [f.name for f in analysis.findings if f.supported]


def test_several_training_records_and_a_heldout_record_from_the_command_line(tmp_path):
    paths = []
    for i, (seed, fs_hz) in enumerate(((31, 50.0), (32, 80.0), (33, 50.0))):
        cols, _ = synthetic.generate(seed, effects=DELAY, duration_s=8.0, fs_hz=fs_hz)
        paths.append(tmp_path / f"r{i}.csv")
        write_measured(paths[-1], cols)
    out = tmp_path / "r.json"
    assert main(["analyze", str(paths[0]), str(paths[1]), "--heldout", str(paths[2]), "--json", str(out)]) == 0
    rep = json.loads(out.read_text())
    assert rep["validation"].startswith("held-out records")
    assert [r["role"] for r in rep["records"]] == ["training", "training", "held out"]
    found = [e for e in rep["effects"] if e["supported"]]
    assert [e["name"] for e in found] == ["transport_delay"]
    assert found[0]["gain"]["heldout"]["scheme"] == rep["validation"]


def test_a_record_under_five_seconds_is_refused(tmp_path, capsys):
    cols, _ = synthetic.generate(11, effects=DELAY, duration_s=4.0, fs_hz=80.0)
    path = tmp_path / "short.csv"
    write_measured(path, cols)
    assert main(["analyze", str(path)]) == 2
    assert "short.csv: 4 s of data; the analysis needs at least 5 s" in capsys.readouterr().err


def test_a_fold_too_small_to_estimate_the_feedforward_keeps_the_model_it_started_from():
    from test_analysis_hidden import pull_seed

    cols, _, cal = pull_seed(900)
    analysis = extend.analyse(loading.prepare(cols, "pull 900"), calibration=cal)
    sub = analysis.submodels["feedforward"]
    usable = np.flatnonzero(sub.usable)
    train = np.zeros(sub.usable.size, dtype=bool)
    train[usable[:5]] = True  # a fold training on five on-target samples
    fold = sub.view(train, sub.usable & ~train)
    effect = EFFECTS["feedforward_error"]
    assert effect.estimate(fold, analysis.fitted) is None
    assert refit_one(analysis.fitted, effect, [], fold) is analysis.fitted
    assert refit_pair(analysis.fitted, effect, effect, [], fold) is analysis.fitted


def test_under_cross_validation_a_change_of_nothing_gains_nothing():
    # the baseline is refitted per fold as the candidate is: neither has seen the samples that judge it
    cols, _ = synthetic.generate(23, effects={}, duration_s=8.0, fs_hz=50.0)
    data = loading.prepare(cols, "short")
    scheme = validation.choose(data)
    sub = submodels.build(data, scheme)[0]["pressure"]
    model = sub.fit_free(nominal_model())
    refitted = heldout_residual(sub, model, lambda view: refit_accepted(model, [], view))
    in_sample = sub.residual(model)
    assert scheme.refit and np.mean(refitted[sub.heldout] ** 2) > np.mean(in_sample[sub.heldout] ** 2)
    nothing = judge(sub, model, Finding("nothing", "p_wg", {}, model), lambda view: view.fit_free(model),
                    lambda view: refit_accepted(model, [], view))
    assert nothing.gain["heldout"]["relative_gain"] == 0.0 and not nothing.supported


@pytest.mark.parametrize("start", [-1.0, 1.0])
def test_the_hysteresis_play_state_at_the_start_of_a_short_record_is_estimated_with_its_width(start):
    cols, _ = synthetic.generate(24, effects={}, duration_s=8.0, fs_hz=50.0)
    truth = nominal_model().replace(hysteresis_pct=8.0, play_start=start)
    noise = np.random.default_rng(24).normal(0.0, 0.5, (2, cols["t"].size))
    p_wg = submodels.actuator_pressure(truth, cols)
    cols["p_wg"] = p_wg + noise[0]
    cols["wg_pos"] = submodels.predict_position(truth, cols, p_wg, 50.0) + noise[1]
    analysis = extend.analyse(loading.prepare(cols, "short"))
    found = {f.name: f for f in analysis.findings if f.supported}
    assert set(found) == {"actuator_hysteresis"}, {n: f.parameters for n, f in found.items()}
    assert abs(found["actuator_hysteresis"].parameters["hysteresis_pct"] - 8.0) <= 1.0
    assert found["actuator_hysteresis"].evidence["play_start"] * start >= 0.5


def test_an_accepted_effect_that_only_stood_in_for_the_others_is_dropped():
    # 5.35 s of ramps with the map linear and no delay: an offset of p_wg accepted first (it helps while the map and
    # the delay are nominal) and the map and the delay estimated around it; once those are estimated without it, the
    # offset no longer helps
    cols, truth = synthetic.with_length(synthetic.generate, 5.0, 15.0)(40023)
    assert set(truth) == {"transport_delay", "pressure_map_shape"}
    data = loading.prepare(cols, "ramps")
    sub = submodels.build(data, validation.choose(data))[0]["pressure"]
    start = sub.nominal = sub.fit_free(nominal_model())
    bias, shape, delay = (EFFECTS[n] for n in ("sensor_bias", "pressure_map_shape", "transport_delay"))
    accepted = [(bias, bias.estimate(sub, start))]
    for effect in (shape, delay):
        accepted.append((effect, Selector(sub).estimate_with(accepted[-1][1].after, effect, [e for e, _ in accepted])))
    assert abs(accepted[0][1].parameters["bias"]) >= 0.5
    _, kept, dropped = Selector(sub).backward(start, accepted[-1][1].after, accepted)
    assert [e for e, _ in kept] == [shape, delay]
    assert [f.name for f in dropped] == ["sensor_bias"] and "dropped" in dropped[0].evidence
    findings = extend.analyse(data).findings
    assert not any(f.name == "sensor_bias" and f.supported for f in findings)
    assert any(f.name == "pressure_map_shape" and f.supported for f in findings)


def test_a_pair_of_weak_effects_replaces_the_offset_that_stood_in_for_them():
    # 7.25 s: a map plateau of 5.8 % and a play of 5.1 %; estimated alone, each is off around the other (plateau
    # 0.8 %, play 1.3 %) and an offset of p_wg of 6.8 kPa helps most; estimated together they explain far more
    cols, truth = synthetic.with_length(synthetic.generate, 5.0, 15.0)(40008)
    assert set(truth) == {"pressure_map_shape", "actuator_hysteresis"}
    data = loading.prepare(cols, "plateau and play")
    found = {f.name: f for f in extend.analyse(data).findings if f.supported}
    assert set(found) == set(truth), {n: f.parameters for n, f in found.items()}
    for name, params in truth.items():
        assert ORACLES[name].matches(params, found[name].parameters, data.fs_hz), found[name].parameters
    assert found["pressure_map_shape"].evidence["over_single"]["effect"] == "sensor_bias"


def test_a_map_shape_is_fitted_with_the_play_it_is_estimated_beside():
    # 12.3 s step test, linear map and a 10.5 % play: the play, estimated first under the quadratic map, is 9.1 %;
    # the linear map fitted with the play's width free is supported, and the play moves to the truth
    cols, truth = synthetic.with_length(synthetic.generate, 5.0, 15.0)(50002)
    assert truth["pressure_map_shape"] == {"shape": "linear"} and set(truth) == {"pressure_map_shape",
                                                                                 "actuator_hysteresis"}
    data = loading.prepare(cols, "linear map and play")
    found = {f.name: f for f in extend.analyse(data).findings if f.supported}
    assert set(found) == set(truth), {n: f.parameters for n, f in found.items()}
    for name, params in truth.items():
        assert ORACLES[name].matches(params, found[name].parameters, data.fs_hz), found[name].parameters


def test_a_delay_is_not_held_near_the_one_the_map_limits_were_fitted_under():
    # 5.35 s of ramps, linear map, no delay: the linear map's limits fitted under the nominal 0.1 s delay absorb most
    # of it (a ramp delayed looks like a shifted map); the short record's delay refits them before its grid search
    cols, truth = synthetic.with_length(synthetic.generate, 5.0, 15.0)(40023)
    assert truth["transport_delay"] == {"delay_s": 0.0}
    data = loading.prepare(cols, "ramps")
    sub = submodels.build(data, validation.choose(data))[0]["pressure"]
    start = sub.nominal = sub.fit_free(nominal_model())
    linear = EFFECTS["pressure_map_shape"].estimate(sub, start)
    assert linear.parameters == {"shape": "linear"} and start.delay_s == pytest.approx(0.1)
    delay = EFFECTS["transport_delay"].estimate(sub, linear.after).parameters["delay_s"]
    assert delay <= 1.5 / data.fs_hz, delay
