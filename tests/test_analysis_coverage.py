"""Submodels from whatever is measured: estimated feeding pressures, the duty -> position path, sensors on every signal."""

import numpy as np
import pytest
import synthetic

from ecuboost.analysis import extend, loading, report


def supported(cols, name="record"):
    """Analyse ``cols``; return the analysis and {(effect, signal): finding} of the supported effects."""
    analysis = extend.analyse(loading.prepare(cols, name))
    return analysis, {(f.name, f.signal): f for f in analysis.findings if f.supported}


def test_without_p_wg_the_duty_to_position_path_is_checked_and_its_effect_named():
    cols, truth = synthetic.generate(61, effects={"transport_delay": {"delay_s": 0.3}}, duration_s=60.0, fs_hz=80.0)
    del cols["p_wg"]
    analysis, found = supported(cols)
    assert "duty_position" in analysis.submodels and "pressure" not in analysis.submodels
    assert set(found) == {("transport_delay", "wg_pos")}, {k: f.parameters for k, f in found.items()}
    assert abs(found["transport_delay", "wg_pos"].parameters["delay_s"] - 0.3) <= 1.0 / 80.0


def test_without_feeding_pressures_they_are_estimated_with_a_warning_and_listed_in_coverage():
    cols, _ = synthetic.generate(62, effects={}, duration_s=30.0, fs_hz=50.0)
    cols["p_ic"] = cols.pop("p_ac") - 5.0
    cols["p_amb"] = cols["p_bc"] + 1.0
    del cols["p_bc"]
    data = loading.prepare(cols, "no feeds")
    analysis = extend.analyse(data)
    rep = report.build_report(analysis, data)
    assert set(rep["coverage"]["pressure"]["estimated"]) == {"p_ac", "p_bc"}
    assert any("no column 'p_ac'" in w for w in rep["warnings"])


def test_an_offset_of_a_logged_feeding_pressure_is_named_on_its_own_path_and_taken_off_the_actuator_input():
    cols, _ = synthetic.generate_signals(64, effects={"sensor_bias": {"bias": -4.0, "sensor": "p_bc"}}, duration_s=40.0,
                                         fs_hz=80.0)
    data = loading.prepare(cols, "offset p_bc")
    analysis = extend.analyse(data)
    found = {(f.name, f.signal): f for f in analysis.findings if f.supported}
    assert set(found) == {("sensor_bias", "p_bc")}, {k: f.parameters for k, f in found.items()}
    assert abs(found["sensor_bias", "p_bc"].parameters["bias"] + 4.0) <= 0.3
    rep = report.build_report(analysis, data)
    assert rep["coverage"]["compressor_inlet"]["signal"] == "p_bc"
    assert abs(rep["coverage"]["pressure"]["corrected"]["p_bc"]["bias_kPa"] + 4.0) <= 0.3
    assert any("p_bc corrected for its sensor (offset -4.0" in line for line in report.coverage_lines(rep))


def test_feeding_pressures_are_compared_only_where_logged_beside_the_boost():
    cols, _ = synthetic.generate_signals(65, effects={}, duration_s=20.0, fs_hz=50.0)
    del cols["p_bc"]
    analysis = extend.analyse(loading.prepare(cols, "no p_bc"))
    assert "compressor_outlet" in analysis.submodels and "compressor_inlet" not in analysis.submodels
    del cols["p_ic"]
    analysis = extend.analyse(loading.prepare(cols, "no p_ic"))
    assert not {"compressor_outlet", "compressor_inlet"} & set(analysis.submodels)


@pytest.mark.parametrize("name, parameters, signal", [
    ("sensor_bias", {"bias": 3.0}, "p_wg"), ("sensor_bias", {"bias": 3.0}, "wg_pos"),
    ("sensor_lag", {"lag_s": 0.15}, "wg_pos")])
def test_a_sensor_effect_on_the_actuator_signals_is_named_as_such(name, parameters, signal):
    cols, _ = synthetic.generate(63, effects={name: dict(parameters, sensor=signal)}, duration_s=60.0, fs_hz=80.0)
    _, found = supported(cols)
    assert set(found) == {(name, signal)}, {k: f.parameters for k, f in found.items()}
    value = found[name, signal].parameters
    key = next(iter(parameters))
    assert abs(value[key] - parameters[key]) <= (0.3 if key == "bias" else 0.02)


def test_a_record_the_model_cannot_describe_is_reported_as_model_structure_not_a_catalogue_name():
    cols, _ = synthetic.generate(64, effects={}, duration_s=40.0, fs_hz=50.0)
    rng = np.random.default_rng(0)
    # the actuator pressure follows its own schedule, unrelated to the duty
    cols["p_wg"] = 150.0 + 40.0 * np.sign(np.sin(2 * np.pi * 0.21 * cols["t"] + 1.0)) + rng.normal(0, 0.5, cols["t"].size)
    data = loading.prepare(cols, "foreign")
    analysis = extend.analyse(data)
    rep = report.build_report(analysis, data)
    assert "pressure" in [m["submodel"] for m in rep["model_structure"]]
    assert not [e for e in rep["effects"] if e["supported"] and e["signal"] == "p_wg"]
    assert "p_wg" in {u["signal"] for u in rep["unexplained"]}


@pytest.mark.parametrize("seed, fs_hz", [(1, 50.0), (2, 50.0), (5, 20.0), (6, 80.0)])
def test_a_steady_clean_record_is_neither_model_structure_nor_an_effect(seed, fs_hz):
    # one duty, mostly one speed: the outputs are sensor noise around a point the nominal model predicts
    n = int(10.0 * fs_hz)
    cols, _ = synthetic.generate(seed, effects={}, duration_s=10.0, fs_hz=fs_hz, duty_pct=np.full(n, 40.0))
    data = loading.prepare(cols, "steady")
    rep = report.build_report(extend.analyse(data), data)
    assert rep["model_structure"] == []
    assert [(e["name"], e["signal"]) for e in rep["effects"] if e["supported"]] == []



def test_the_same_offset_on_two_boost_pressures_is_taken_for_the_boost_level_not_their_sensors():
    cols, _ = synthetic.generate_signals(66, effects={}, duration_s=40.0, fs_hz=80.0)
    cols["p_ic"] = cols["p_ic"] + 1.5
    cols["p_im"] = cols["p_im"] + 1.5  # two sensors 1.5 kPa above the model: one cause upstream of both
    analysis, found = supported(cols, "boost level")
    assert not found, {k: f.parameters for k, f in found.items()}
    offsets = {f.signal: f for f in analysis.findings if f.name == "sensor_bias" and f.signal in ("p_ic", "p_im")}
    assert set(offsets) == {"p_ic", "p_im"}
    assert all("the plant's boost level is off" in f.evidence["withheld"] for f in offsets.values())
    cols["p_im"] = cols["p_im"] - 1.5  # now only the p_ic sensor reads 1.5 kPa high
    _, found = supported(cols, "p_ic offset")
    assert set(found) == {("sensor_bias", "p_ic")}, {k: f.parameters for k, f in found.items()}
    assert abs(found["sensor_bias", "p_ic"].parameters["bias"] - 1.5) <= 0.3
