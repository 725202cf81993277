"""Fit coordinates: scales and offsets applied to the plant file's scalars and tables, bounds around a start model."""

import math

import numpy as np
import pytest

from ecuboost.fit import parameters
from ecuboost.plant import load_plant_parameters


def vector(**values):
    return np.array([values.get(name, 0.0) for name in parameters.NAMES])


def test_scale_multiplies_every_key_and_table_entry():
    base = load_plant_parameters()
    out = parameters.overrides(base, vector(compressor_efficiency=math.log(1.1), actuator_time=math.log(2.0)))
    assert out["turbo.compressor_eta_max"] == pytest.approx(0.74 * 1.1)
    assert out["turbo.compressor_eta_min"] == pytest.approx(0.45 * 1.1)
    assert out["actuator.dynamics_T_s"] == pytest.approx([0.20, 0.24, 0.30, 0.36])
    assert set(out) == {"turbo.compressor_eta_max", "turbo.compressor_eta_min", "actuator.dynamics_T_s"}


def test_offset_adds_kPa_to_the_spring_pressure_table():
    base = load_plant_parameters()
    out = parameters.overrides(base, vector(spring_pressure=-10.0))
    assert out["actuator.position_p0_kPa"] == pytest.approx([96.8, 96.2, 98.8, 103.4, 102.5, 96.1, 99.7])
    plant = base.with_overrides(out)
    assert plant["actuator.position_p0_kPa"][0] == pytest.approx(96.8)


def test_offset_bounds_follow_the_start_model_floor(tmp_path):
    start = tmp_path / "start.toml"
    start.write_text("[sensor]\np_ic_lag_s = 0.05\n")
    lower, upper = parameters.bounds(load_plant_parameters(start))
    i = parameters.NAMES.index("p_ic_lag")
    assert lower[i] == pytest.approx(-0.05) and upper[i] == pytest.approx(0.45)
    j = parameters.NAMES.index("turbine_power")
    assert lower[j] == pytest.approx(-3 * math.log(1.3)) and upper[j] == pytest.approx(3 * math.log(1.3))


def test_every_candidate_names_plant_keys_and_the_bounds_stay_valid():
    base = load_plant_parameters()
    lower, upper = parameters.bounds(base)
    for z in (lower, upper):
        base.with_overrides(parameters.overrides(base, z * 0.999))  # validated plant at both corners
    assert all(key in base.values for c in parameters.CANDIDATES for key in c.keys)
