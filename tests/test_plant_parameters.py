"""Tests of the plant parameter file: shipped defaults, model-file overrides, clear errors."""

import pytest

from ecuboost.errors import ModelParameterError
from ecuboost.plant import default_plant_path, load_plant_parameters
from ecuboost.plant.parameters import P_DELAY, P_SHAPE, SCALARS


def write(tmp_path, text, name="model.toml"):
    """Write a model TOML in tmp_path and return its path."""
    path = tmp_path / name
    path.write_text(text)
    return path


def test_defaults_are_the_nominal_thesis_model():
    p = load_plant_parameters()
    assert p["actuator.delay_s"] == 0.1
    assert p["actuator.pressure_shape"] == "quadratic"
    assert (p["actuator.quadratic_u_min_pct"], p["actuator.quadratic_u_max_pct"], p["actuator.quadratic_alpha"]) == (
        12.5, 94.5, 0.25)
    assert (p["actuator.linear_u_min_pct"], p["actuator.linear_u_max_pct"]) == (8.2, 74.0)
    assert p["restriction.tol_kPa"] == 0.01
    for knob in ("actuator.hysteresis_pct", "sensor.p_ic_bias_kPa", "sensor.p_ic_lag_s", "sensor.pulsation_kPa"):
        assert p[knob] == 0.0
    assert p["actuator.gain_ratio"] == 1.0
    assert p.sources == (str(default_plant_path()),)


def test_every_shipped_parameter_names_its_source():
    for line in default_plant_path().read_text().splitlines():
        if "=" in line and not line.lstrip().startswith("#"):
            assert "[" in line.split("#", 1)[-1] and "#" in line, f"no source on: {line}"


def test_model_file_overrides_and_is_packed(tmp_path):
    path = write(tmp_path, '[actuator]\ndelay_s = 0.2\npressure_shape = "linear"\n'
                           'dynamics_N_rpm = [1000.0, 6000.0]\ndynamics_T_s = [0.1, 0.2]\ndynamics_beta = [1.0, 2.0]\n')
    p = load_plant_parameters(path)
    assert p["actuator.delay_s"] == 0.2 and p.array[P_DELAY] == 0.2
    assert p.array[P_SHAPE] == 0
    assert p["turbo.inertia_kg_m2"] == load_plant_parameters()["turbo.inertia_kg_m2"]
    assert p.sources[-1] == str(path)


@pytest.mark.parametrize("text, words", [
    ("[actuator]\ndelay = 0.2\n", ["unknown parameter", "actuator.delay"]),
    ("[nosuch]\nx = 1\n", ["unknown parameter", "nosuch.x"]),
    ("delay_s = 0.2\n", ["inside a [section]", "delay_s"]),
    ("[actuator]\ndelay_s = -0.1\n", ["actuator.delay_s", ">= 0"]),
    ("[actuator]\ndelay_s = 'x'\n", ["actuator.delay_s", "finite number"]),
    ("[actuator]\npressure_shape = 'cubic'\n", ["actuator.pressure_shape", "linear"]),
    ("[actuator]\nposition_k_pct_per_kPa = [0.1, 0.2]\n", ["position_k_pct_per_kPa", "2 values"]),
    ("[actuator]\ndynamics_N_rpm = [3000.0, 2000.0, 4000.0, 5000.0]\n", ["dynamics_N_rpm", "increase"]),
    ("[actuator]\nquadratic_u_min_pct = 95.0\n", ["quadratic_u_min_pct < actuator.quadratic_u_max_pct"]),
    ("[turbo]\ninertia_kg_m2 = 0.0\n", ["turbo.inertia_kg_m2", "> 0"]),
    ("[actuator\n", ["not valid TOML"]),
])
def test_bad_model_files_name_file_and_key(tmp_path, text, words):
    path = write(tmp_path, text)
    with pytest.raises(ModelParameterError) as err:
        load_plant_parameters(path)
    assert str(path) in str(err.value)
    for word in words:
        assert word in str(err.value)


def test_missing_model_file(tmp_path):
    with pytest.raises(ModelParameterError, match="no such model file"):
        load_plant_parameters(tmp_path / "absent.toml")


def test_with_overrides_validates_and_keeps_the_original():
    p = load_plant_parameters()
    q = p.with_overrides({"sensor.p_ic_bias_kPa": 2.0})
    assert q["sensor.p_ic_bias_kPa"] == 2.0 and p["sensor.p_ic_bias_kPa"] == 0.0
    with pytest.raises(ModelParameterError, match="unknown parameter"):
        p.with_overrides({"sensor.bias": 1.0})
    assert len(SCALARS) == len(set(SCALARS))
