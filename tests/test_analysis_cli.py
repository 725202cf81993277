"""`ecuboost analyze` on plant simulations with one catalogue effect added through the plant's knobs."""

import json

import numpy as np
import pytest
from analysis_truth import parameter_ok

from ecuboost.analysis import synth
from ecuboost.analysis.nominal import nominal_model
from ecuboost.cli import main
from ecuboost.measured import write_measured
from ecuboost.plant import load_plant_parameters
from ecuboost.plant.simulate import simulate_open_loop

MODEL_KEYS = {
    "transport_delay": ("actuator.delay_s", "delay_s"),
    "actuator_hysteresis": ("actuator.hysteresis_pct", "width_pct"),
    "gain_error": ("actuator.gain_ratio", "ratio"),
    "sensor_bias": ("sensor.p_ic_bias_kPa", "bias_kPa"),
    "sensor_lag": ("sensor.p_ic_lag_s", "tau_s"),
}
"""Effect -> (plant parameter the extended model file must carry, reported parameter it must equal)."""


@pytest.mark.parametrize("name", synth.PLANT_EFFECTS)
def test_analyze_finds_the_effect_added_to_a_plant_simulation(tmp_path, name):
    rng = np.random.default_rng(len(name))
    effects = {name: synth.draw_effect(name, rng, nominal_model())}
    cols, truth = synth.generate_plant(40 + len(name), effects=effects, fs_hz=80.0)
    csv_path, json_path, model_path = tmp_path / "run.csv", tmp_path / "r.json", tmp_path / "model.toml"
    write_measured(csv_path, cols)
    assert main(["analyze", str(csv_path), "--json", str(json_path), "--report", str(tmp_path / "rep"),
                 "--model-out", str(model_path)]) == 0
    report = json.loads(json_path.read_text())
    found = {e["name"]: e for e in report["effects"] if e["supported"]}
    assert set(found) == {name}, {n: e["parameters"] for n, e in found.items()}
    effect = found[name]
    assert parameter_ok(name, truth[name], effect["parameters"], 80.0), effect["parameters"]
    assert effect["gain"]["heldout"]["after"] < effect["gain"]["heldout"]["before"]
    assert (tmp_path / "rep" / "report.md").is_file() and (tmp_path / "rep" / "boost.png").is_file()
    model = load_plant_parameters(model_path)
    if name in MODEL_KEYS:
        key, reported = MODEL_KEYS[name]
        assert model[key] == pytest.approx(effect["parameters"][reported])


def test_extended_model_file_reproduces_the_data_better_than_the_nominal_plant(tmp_path):
    effects = {"sensor_bias": {"bias_kPa": 4.0}, "transport_delay": {"delay_s": 0.22}}
    rng = np.random.default_rng(5)
    schedule = synth.plant_schedule(rng, 60.0)
    truth = load_plant_parameters().with_overrides(synth.plant_overrides(effects))
    cols = simulate_open_loop(truth, schedule, 60.0, 80.0, noise={"p_ic": 0.3, "p_wg": 0.5, "wg_pos": 0.5})
    csv_path, model_path = tmp_path / "run.csv", tmp_path / "model.toml"
    write_measured(csv_path, {k: cols[k] for k in ("t", "N", "throttle", "wg_dc", "p_amb", "T_amb", "p_ic",
                                                    "p_ac", "p_bc", "p_wg", "wg_pos")})
    assert main(["analyze", str(csv_path), "--model-out", str(model_path)]) == 0
    extended = simulate_open_loop(load_plant_parameters(model_path), schedule, 60.0, 80.0)
    nominal = simulate_open_loop(load_plant_parameters(), schedule, 60.0, 80.0)
    for signal in ("p_ic", "p_wg"):
        err_ext = np.mean((extended[signal] - cols[signal]) ** 2)
        err_nom = np.mean((nominal[signal] - cols[signal]) ** 2)
        assert err_ext < 0.2 * err_nom, (signal, err_ext, err_nom)
