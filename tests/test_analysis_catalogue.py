"""The catalogue over every signal: drift with any slow signal, sensor effects and boost gain on every measured signal.

Rates are printed per effect for each generator; detection must reach 95 % with no false positive on clean seeds.
"""

import warnings

import numpy as np
import pytest
import sweeps
import synthetic
from test_analysis_hidden import check, check_seed

from scipy.signal import lsim, step

from ecuboost.analysis import extend, loading, report, series
from ecuboost.analysis.effects import load_catalogue
from ecuboost.analysis.effects.position import is_slow
import oracles
from oracles import ORACLES


def test_a_slow_signal_is_one_its_moving_average_follows():
    t = np.arange(0.0, 60.0, 0.02)
    rng = np.random.default_rng(3)
    assert is_slow(np.cos(2 * np.pi * t / 40.0), 50.0)
    assert is_slow(290.0 + 0.3 * t + rng.normal(0.0, 0.2, t.size), 50.0)  # warming up by 18 K, 0.2 K noise
    assert not is_slow(np.where(np.sin(2 * np.pi * t / 10.0) > 0, 4000.0, 2500.0), 50.0)  # speed steps every 5 s
    assert not is_slow(rng.normal(size=t.size), 50.0)
    assert not is_slow(np.full(t.size, 101.3), 50.0)


def test_every_catalogue_effect_has_one_oracle_under_its_name():
    assert sorted(ORACLES) == sorted(load_catalogue())
    assert len(oracles.named(oracles.Oracle)) == len(ORACLES)  # no two oracles of one effect


def test_opening_and_closing_time_constants_give_the_step_responses_of_eq_2_6():
    dt, T_open, T_close, beta = 0.005, 0.08, 0.25, 1.6
    x = np.r_[np.zeros(10), np.full(800, 50.0), np.zeros(800)]
    n = x.size
    y = series.directional_lead_lag(x, dt, np.full(n, T_open), T_close / T_open, np.full(n, beta))
    t = np.arange(800) * dt
    for T, start, sign in ((T_open, 10, 1.0), (T_close, 810, -1.0)):
        _, unit = step(([beta * T, 1.0], [T * T, 2.0 * T, 1.0]), T=t)
        expected = (50.0 if sign < 0 else 0.0) + sign * 50.0 * unit
        # the output k samples after the step has seen the step for k sample steps (exact ZOH)
        assert np.max(np.abs(y[start: start + 800] - expected)) < 1e-9 * 50.0


def test_a_parameter_drifting_with_any_slow_signal_is_found_with_the_signal_named(capsys):
    check(capsys, range(120, 126), range(520, 523), synthetic.generate_drift)


def test_opening_closing_and_slow_mode_position_dynamics_are_found(capsys):
    check(capsys, range(130, 136), range(530, 532), synthetic.generate_dynamics)


def test_a_path_of_another_structure_falls_back_to_an_empirical_map_with_its_lag():
    cols, _ = synthetic.generate_rising(11, n_effects=0, fs_hz=80.0)
    data = loading.prepare(cols, "rising valve")
    analysis = extend.analyse(data)
    rep = report.build_report(analysis, data)
    structure = {m["submodel"]: m for m in rep["model_structure"]}
    assert set(structure) == {"pressure"}
    fallback = structure["pressure"]["fallback"]
    assert structure["pressure"]["explained_share_extended"] < 0.5 and fallback["explained_share"] > 0.95
    assert fallback["driver"] == "wg_dc" and abs(fallback["tau_s"] - synthetic.RISING_LAG_S) <= 0.01
    assert np.all(np.diff(fallback["map"]) > -1.0)  # the map rises with the duty, as the record's valve
    assert fallback["map"][-1] - fallback["map"][0] > 20.0
    assert not [e for e in rep["effects"] if e["supported"]]


def test_boost_that_falls_with_the_duty_falls_back_to_an_empirical_map():
    cols, _ = synthetic.generate_signals(3, n_effects=0, duration_s=40.0, fs_hz=50.0)
    t = cols["t"]
    boost = cols["p_amb"] + 20.0 + 80.0 * (1.0 - cols["wg_dc"] / 100.0)  # the plant's boost rises with the duty
    _, boost, _ = lsim(([[-2.0]], [[2.0]], [[1.0]], [[0.0]]), boost, t, X0=[boost[0]])
    cols["p_ic"] = boost + np.random.default_rng(1).normal(0.0, 0.4, t.size)
    data = loading.prepare(cols, "falling boost")
    rep = report.build_report(extend.analyse(data), data)
    structure = {m["submodel"]: m for m in rep["model_structure"]}
    assert "boost" in structure and structure["boost"]["fallback"]["explained_share"] > 0.95
    assert structure["boost"]["fallback"]["map"][0] - structure["boost"]["fallback"]["map"][-1] > 60.0
    assert not [e for e in rep["effects"] if e["supported"] and e["signal"] == "p_ic"]


def test_effects_are_tested_on_the_fallback(capsys):
    check(capsys, range(140, 144), range(540, 542), synthetic.generate_rising)


def test_sensor_effects_and_boost_gain_on_every_measured_signal_are_found(capsys):
    check(capsys, range(160, 170), range(560, 563), synthetic.generate_signals)


def test_sensor_effects_on_the_feeding_pressures_are_found_and_not_blamed_on_the_actuator(capsys):
    check(capsys, range(170, 176), range(570, 572), synthetic.generate_feeds)


@pytest.mark.parametrize("name, signal", [(n, s) for table in (synthetic.SIGNAL_EFFECTS, synthetic.FEED_EFFECTS)
                                          for n, signals in table.items() for s in signals])
def test_each_sensor_effect_on_each_signal_is_found_with_its_parameter(name, signal):
    rng = np.random.default_rng(len(name) * 31 + len(signal))
    parameters = ORACLES[name].draw(rng, None, signal) if name == "gain_error" else ORACLES[name].draw(rng, None)
    effects = {name: dict(parameters, sensor=signal)}
    cols, _ = generate_with(effects, seed=len(name) + 7 * len(signal))
    data = loading.prepare(cols, f"{name} on {signal}")
    found = {(f.name, f.signal): f for f in extend.analyse(data).findings if f.supported}
    assert set(found) == {(name, signal)}, {k: f.parameters for k, f in found.items()}
    assert ORACLES[name].matches(effects[name], found[name, signal].parameters, data.fs_hz), found[name, signal].parameters


def test_a_lag_of_the_p_wg_sensor_is_not_taken_for_position_dynamics():
    cols, truth = synthetic.generate_signals(1303)  # a 0.23 s lag on p_wg, 100 Hz, 88 s
    assert set(truth) == {"sensor_lag"} and truth["sensor_lag"]["sensor"] == "p_wg"
    data = loading.prepare(cols, "lagged p_wg")
    found = {(f.name, f.signal): f for f in extend.analyse(data).findings if f.supported}
    assert set(found) == {("sensor_lag", "p_wg")}, {k: f.parameters for k, f in found.items()}


def test_a_position_sensor_bias_is_told_from_the_opening_pressure_by_the_closed_valve_and_boost_stays_clean():
    cols, truth = synthetic.generate_signals(1355)  # wg_pos read 5.09 % low: the closed valve reads about -5 %
    assert set(truth) == {"sensor_bias"} and truth["sensor_bias"]["sensor"] == "wg_pos"
    data = loading.prepare(cols, "offset position")
    analysis = extend.analyse(data)
    found = {(f.name, f.signal): f for f in analysis.findings if f.supported}
    assert set(found) == {("sensor_bias", "wg_pos")}, {k: f.parameters for k, f in found.items()}
    assert ORACLES["sensor_bias"].matches(truth["sensor_bias"], found["sensor_bias", "wg_pos"].parameters, data.fs_hz)
    assert abs(analysis.extended.dp0_kPa) < 0.2  # the bias is not traded for an opening-pressure offset


def generate_with(effects, seed, duration_s=40.0, fs_hz=80.0):
    """``synthetic.generate_signals`` with the given hidden ``effects`` instead of drawn ones."""
    return synthetic.generate_signals(seed, duration_s=duration_s, fs_hz=fs_hz, effects=effects)


@pytest.mark.slow
@sweeps.seeds(range(1200, 1240), range(2200, 2210))
def test_drift_many_seeds(sweep, seed, n_effects):
    check_seed(sweep, seed, n_effects, synthetic.generate_drift)


@pytest.mark.slow
@sweeps.seeds(range(1300, 1360), range(2300, 2315))
def test_sensor_effects_and_boost_gain_many_seeds(sweep, seed, n_effects):
    check_seed(sweep, seed, n_effects, synthetic.generate_signals)


@pytest.mark.slow
@sweeps.seeds(range(1700, 1740), range(2700, 2710))
def test_sensor_effects_on_the_feeding_pressures_many_seeds(sweep, seed, n_effects):
    check_seed(sweep, seed, n_effects, synthetic.generate_feeds)


@pytest.mark.slow
@sweeps.seeds(range(1500, 1530), range(2500, 2510))
def test_position_dynamics_many_seeds(sweep, seed, n_effects):
    check_seed(sweep, seed, n_effects, synthetic.generate_dynamics)


@pytest.mark.slow
@sweeps.seeds(range(1600, 1620), range(2600, 2606))
def test_effects_on_the_fallback_many_seeds(sweep, seed, n_effects):
    check_seed(sweep, seed, n_effects, synthetic.generate_rising)


def test_a_ramp_logged_at_5_hz_has_no_constant_speed_spectrum_to_show_a_pulsation_peak():
    # speed changes by more than 20 rpm every sample: each constant-speed segment is one sample long
    cols, _, cal = synthetic.generate_pull(9308, {}, fs_hz=5.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        analysis = extend.analyse(loading.prepare(cols, "pull at 5 Hz"), calibration=cal)
    pulsation = next(f for f in analysis.findings if f.name == "aliased_pulsation" and f.signal == "p_ic")
    assert pulsation.evidence["spectral_peak_ratio"] is None
