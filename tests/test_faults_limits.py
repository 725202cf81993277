"""Inputs the run cannot honour are refused before it starts, with the number: memory and time budgets,
non-finite plant states, scenario values outside the bus's ranges; one sample a sensor cannot read
does not decide the analysis."""

import json

import numpy as np
import pytest

from ecuboost.errors import SimulationDiverged
from ecuboost.measured import mask_unreadable, write_measured
from ecuboost.plant import Plant, load_plant_parameters
from ecuboost.plant.engine import new_outputs, new_state, plant_step
from ecuboost.plant.layout import S_TIME
from ecuboost.sim import Schedule
from ecuboost.sim.simulate import ROW_LEN, Loop

import synthetic

from faults import SCENARIOS, files_under, one_line_error, run_main


def _scenario(tmp_path, name, replace):
    """Write a copy of shipped scenario ``name`` with the (old, new) text replacements; return its path."""
    text = (SCENARIOS / f"{name}.toml").read_text()
    for old, new in replace:
        assert old in text
        text = text.replace(old, new)
    path = tmp_path / f"{name}_edited.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("replace, words", [
    ([("duration = 12.0", "duration = 1e7")], ["would need", "GiB", "rows"]),
    ([("p_amb = 101.3", "p_amb = 101.3\ndt = 1e-12")], ["plant steps", "dt = 1e-12 s"]),
], ids=["duration 1e7 s", "dt 1e-12 s"])
def test_a_run_beyond_the_budget_is_refused_before_it_starts(replace, words, tmp_path, capsys):
    scenario = _scenario(tmp_path, "duty_steps", replace)
    code, _, err = run_main(capsys, ["sim", "--scenario", scenario, "-o", tmp_path / "out" / "run.csv"])
    assert code == 2
    line = one_line_error("sim", err)
    assert "duty_steps_edited.toml" in line and all(w in line for w in words), line
    assert not (tmp_path / "out").exists()


def test_a_model_whose_delay_line_exceeds_the_budget_is_refused(tmp_path, capsys):
    model = tmp_path / "model.toml"
    model.write_text("[actuator]\ndelay_s = 1e7\n")
    code, _, err = run_main(capsys, ["sim", "--scenario", SCENARIOS / "duty_steps.toml", "--model", model,
                                     "-o", tmp_path / "run.csv"])
    assert code == 2
    assert "delay line (1e+07 s at dt = 0.001 s) would need 74.5 GiB" in one_line_error("sim", err)
    assert not (tmp_path / "run.csv").exists()


def test_a_model_that_diverges_stops_naming_time_and_state(tmp_path, capsys):
    model = tmp_path / "model.toml"
    model.write_text("[turbo]\ninertia_kg_m2 = 1e-12\n")
    code, _, err = run_main(capsys, ["sim", "--scenario", SCENARIOS / "duty_steps.toml", "--model", model,
                                     "-o", tmp_path / "run.csv"])
    assert code == 2
    line = one_line_error("sim", err)
    assert "not finite" in line and ("t = " in line or "warm-up" in line), line
    assert files_under(tmp_path) == {model}


def _first_non_finite_step(params, duty=40.0, throttle=100.0, N=3000.0, limit=100_000):
    """Index of the first plant step with a non-finite output, stepping from Python and checking with numpy."""
    state, out = new_state(params, 0.001, 101.3, 298.0), new_outputs()
    for i in range(limit):
        plant_step(params.array, state, out, duty, throttle, N, 101.3, 298.0)
        if not np.isfinite(out).all():
            return i
    raise AssertionError("the plant did not diverge")


DIVERGING = {"turbo.inertia_kg_m2": 1e-12}
"""A shaft so light that the explicit step diverges within a few dozen steps."""


def test_the_compiled_plant_stops_at_the_first_non_finite_step_and_names_it():
    params = load_plant_parameters().with_overrides(DIVERGING, "test")
    first = _first_non_finite_step(params)
    plant = Plant(params)
    with pytest.raises(SimulationDiverged, match=rf"the plant state is not finite at t = {(first + 1) * 0.001:.6g} s "
                                                 r"\((p_ic|p_im|p_ac|p_bc|p_wg|wg_pos|m_air|w_tc|p_em) = "):
        plant.advance(10.0, 40.0, 100.0, 3000.0)
    assert plant.t == pytest.approx((first + 1) * 0.001)  # stopped there, not after the 10 s asked


def test_the_compiled_simulation_loop_stops_at_the_first_non_finite_step():
    params = load_plant_parameters().with_overrides(DIVERGING, "test")
    first = _first_non_finite_step(params)
    loop = Loop(params)
    schedule = Schedule(np.array([0.0]), np.array([[3000.0, 100.0, 40.0, np.nan]]), np.array([0.0]))
    rows = np.full((1001, ROW_LEN), np.nan)
    with pytest.raises(SimulationDiverged, match=rf"^probe: the plant state is not finite at t = "
                                                 rf"{(first + 1) * 0.001:.6g} s"):
        loop.run(schedule, 10_000, rows, 0.01, where="probe")
    assert loop.state[S_TIME] == pytest.approx((first + 1) * 0.001)
    recorded = rows[:, 0]
    assert np.isfinite(recorded).sum() == first // 10 + 1  # rows up to the last finite step only


@pytest.mark.parametrize("replace, words", [
    ([("p_ref = 175.0", "p_ref = 500.0")], ["segment 2", "p_ref = 500", "[0, 400]", "BoostRequest.p_ref"]),
    ([("N = 4500.0", "N = 9000.0")], ["segment 5", "N = 9000", "[0, 8000]", "OperatingPoint.N_req"]),
], ids=["p_ref 500 kPa", "N 9000 rpm"])
def test_bench_scenario_values_outside_the_bus_ranges_are_refused(replace, words, tmp_path, capsys):
    scenario = _scenario(tmp_path, "demo", replace)
    code, _, err = run_main(capsys, ["bench", "--scenario", scenario, "-o", tmp_path / "run"])
    assert code == 2
    line = one_line_error("bench", err)
    assert all(w in line for w in words), line
    assert not (tmp_path / "run").exists()


def test_unreadable_samples_are_masked_counted_and_named():
    columns = {"t": np.arange(5.0), "p_ic": np.array([150.0, 1e4, 151.0, -3.0, 152.0]),
               "wg_dc": np.array([10.0, 20.0, 30.0, 40.0, 50.0])}
    warnings = mask_unreadable(columns, "x.csv")
    assert np.isnan(columns["p_ic"][[1, 3]]).all() and np.isfinite(columns["p_ic"][[0, 2, 4]]).all()
    assert warnings == ["x.csv: column 'p_ic': 2 samples beyond what the sensor can read [1, 1000] masked "
                        "(first: sample 2, 10000.0)"]
    assert np.isfinite(columns["wg_dc"]).all()


def test_a_closed_wastegate_read_through_an_offset_position_sensor_is_kept():
    columns = {"t": np.arange(4.0), "wg_pos": np.array([-6.0, 50.0, 106.0, -30.0])}
    warnings = mask_unreadable(columns, "x.csv")
    assert np.isfinite(columns["wg_pos"][:3]).all() and np.isnan(columns["wg_pos"][3])
    assert len(warnings) == 1


def _supported(report_path):
    """Return {effect name: parameters} of the supported effects in an analyze JSON report."""
    report = json.loads(report_path.read_text())
    return {e["name"]: e["parameters"] for e in report["effects"] if e["supported"]}, report["warnings"]


def test_one_outlier_sample_does_not_flip_the_analysis(tmp_path, capsys):
    cols, _ = synthetic.generate_plant(11, effects={"transport_delay": {"delay_s": 0.25}}, duration_s=60.0, fs_hz=80.0)
    write_measured(tmp_path / "clean.csv", cols)
    p_ic = cols["p_ic"].copy()
    p_ic[2400] = 1e4
    write_measured(tmp_path / "spiked.csv", dict(cols, p_ic=p_ic))
    for name in ("clean", "spiked"):
        assert run_main(capsys, ["analyze", tmp_path / f"{name}.csv", "--json", tmp_path / f"{name}.json"])[0] == 0
    clean, _ = _supported(tmp_path / "clean.json")
    spiked, warnings = _supported(tmp_path / "spiked.json")
    assert list(clean) == ["transport_delay"]
    assert list(spiked) == list(clean)
    assert spiked["transport_delay"]["delay_s"] == pytest.approx(clean["transport_delay"]["delay_s"], abs=0.0125)
    assert any("'p_ic': 1 samples beyond what the sensor can read" in w for w in warnings)
