"""`ecuboost analyze` on data from `ecuboost sim` with one catalogue effect added through a model file."""

import json

import numpy as np
import pytest
import synthetic
import tomli_w

from ecuboost.analysis.effects import EFFECTS
from ecuboost.analysis.model import nominal_model
from ecuboost.cli import main
from ecuboost.measured import read_measured, write_measured
from ecuboost.plant import load_plant_parameters
from oracles import ORACLES

def write_toml(path, flat):
    """Write 'section.key' -> value as a two-level TOML file; return the path."""
    doc = {}
    for key, value in flat.items():
        section, name = key.split(".")
        doc.setdefault(section, {})[name] = value
    path.write_bytes(tomli_w.dumps(doc).encode())
    return path


def write_scenario(path, seed, duration_s=90.0):
    """Write an open-loop scenario (random speed segments and duty steps, 80 Hz, noise) for ``ecuboost sim``."""
    schedule = synthetic.plant_schedule(np.random.default_rng(seed), duration_s)
    segments = [{"t": float(t), "N": float(v[0]), "throttle": float(v[1]), "wg_dc": float(v[2]), "ramp": bool(r)}
                for t, v, r in zip(schedule.t, schedule.values, schedule.ramp)]
    segments[0].pop("ramp")
    doc = {"duration": duration_s, "sample_rate": 80.0, "mode": "open_loop", "p_amb": 99.0, "T_amb": 290.0,
           "seed": seed, "sensors": {"noise": {"p_ic": 0.3, "p_wg": 0.6, "wg_pos": 0.5, "p_ac": 0.2, "p_bc": 0.2}},
           "segment": segments}
    path.write_bytes(tomli_w.dumps(doc).encode())
    return path


@pytest.mark.parametrize("name", synthetic.PLANT_EFFECTS)
def test_analyze_finds_the_effect_added_to_ecuboost_sim(tmp_path, name):
    rng = np.random.default_rng(len(name))
    effects = {name: ORACLES[name].draw(rng, nominal_model())}
    model = write_toml(tmp_path / "hidden.toml", synthetic.plant_overrides(effects))
    scenario = write_scenario(tmp_path / "scenario.toml", 40 + len(name))
    csv_path, json_path, out_model = tmp_path / "run.csv", tmp_path / "r.json", tmp_path / "model.toml"
    assert main(["sim", "--scenario", str(scenario), "--model", str(model), "-o", str(csv_path)]) == 0
    assert main(["analyze", str(csv_path), "--json", str(json_path), "--report", str(tmp_path / "rep"),
                 "--model-out", str(out_model)]) == 0
    report = json.loads(json_path.read_text())
    found = {e["name"]: e for e in report["effects"] if e["supported"]}
    assert set(found) == {name}, {n: e["parameters"] for n, e in found.items()}
    effect = found[name]
    assert ORACLES[name].matches(effects[name], effect["parameters"], 80.0), effect["parameters"]
    assert effect["gain"]["heldout"]["after"] < effect["gain"]["heldout"]["before"]
    assert (tmp_path / "rep" / "report.md").is_file() and (tmp_path / "rep" / "boost.png").is_file()
    extended = load_plant_parameters(out_model)
    knob = EFFECTS[name].knob(effect["signal"])
    if knob is not None:
        key, reported = knob
        value = effect["parameters"][reported]
        assert extended[key] == (value if isinstance(value, str) else pytest.approx(value))


def test_ecuboost_sim_runs_the_extended_model_and_it_leaves_nothing_to_find(tmp_path):
    hidden = {"sensor_bias": {"bias": 4.0}, "transport_delay": {"delay_s": 0.22}}
    model = write_toml(tmp_path / "hidden.toml", synthetic.plant_overrides(hidden))
    scenario = write_scenario(tmp_path / "scenario.toml", 5, duration_s=60.0)
    data, out_model = tmp_path / "data.csv", tmp_path / "extended.toml"
    assert main(["sim", "--scenario", str(scenario), "--model", str(model), "-o", str(data)]) == 0
    assert main(["analyze", str(data), "--model-out", str(out_model)]) == 0
    assert main(["sim", "--scenario", str(scenario), "--model", str(out_model), "-o", str(tmp_path / "ext.csv")]) == 0
    assert main(["sim", "--scenario", str(scenario), "-o", str(tmp_path / "nom.csv")]) == 0
    measured, ext, nom = (read_measured(p) for p in (data, tmp_path / "ext.csv", tmp_path / "nom.csv"))
    for signal in ("p_ic", "p_wg"):
        err_ext = np.mean((ext[signal] - measured[signal]) ** 2)
        err_nom = np.mean((nom[signal] - measured[signal]) ** 2)
        assert err_ext < 0.2 * err_nom, (signal, err_ext, err_nom)
    again = tmp_path / "again.json"
    assert main(["analyze", str(data), "--model", str(out_model), "--json", str(again)]) == 0
    assert not [e["name"] for e in json.loads(again.read_text())["effects"] if e["supported"]]


def test_analyze_says_which_fallback_replaced_a_path_and_what_was_tested_on_it(tmp_path, capsys):
    cols, truth = synthetic.generate_rising(1609)  # actuator pressure rising with the duty, a 0.25 s delay, 80 Hz
    csv_path, json_path = tmp_path / "rising.csv", tmp_path / "r.json"
    write_measured(csv_path, cols)
    assert main(["analyze", str(csv_path), "--json", str(json_path), "--report", str(tmp_path / "rep")]) == 0
    lines = [line for line in capsys.readouterr().out.splitlines() if line.startswith("model_structure:")]
    structure = json.loads(json_path.read_text())["model_structure"]
    assert [m["submodel"] for m in structure] == ["pressure"] and len(lines) == 1
    fallback = structure[0]["fallback"]
    assert fallback["describes"] and fallback["supported"] == ["transport_delay"]
    assert {"transport_delay", "actuator_hysteresis"} <= set(fallback["tested"])
    line = lines[0]
    assert "empirical fallback: map of wg_dc (8 knots" in line
    assert f"with a {fallback['tau_s']:.3g} s lag explains {fallback['explained_share']:.0%}" in line
    assert f"tested on it: {', '.join(fallback['tested'])}" in line
    delay = float(line.split("supported: transport_delay delay_s=")[1])
    assert ORACLES["transport_delay"].matches(truth["transport_delay"], {"delay_s": delay}, 80.0), delay
    assert line.split("model_structure: ")[1] in (tmp_path / "rep" / "report.md").read_text()
