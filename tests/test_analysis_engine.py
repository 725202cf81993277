"""A record from another engine: reported as such with the commands that fit it, no scale factor named as a cause."""

import numpy as np
import pytest
import synthetic

from ecuboost.analysis import engine, extend, loading, report
from ecuboost.cli import main
from ecuboost.measured import write_measured
from ecuboost.plant import load_plant_parameters
from ecuboost.sim.simulate import simulate_open_loop

OTHER_ENGINE = {"engine.displacement_m3": 2.6e-3}
"""A 2.6-litre engine on the shipped plant's turbo: boost some 25 kPa higher on average."""


@pytest.fixture(scope="module")
def other():
    """(columns of a 40 s duty-step record of OTHER_ENGINE at 50 Hz with an ECU log's plant columns, its plant)."""
    params = load_plant_parameters().with_overrides(OTHER_ENGINE, "another engine")
    rng = np.random.default_rng(3)
    cols = simulate_open_loop(params, synthetic.plant_schedule(rng, 40.0), 40.0, sample_rate_Hz=50.0,
                              noise={"p_ic": 0.3}, seed=4)
    return {k: cols[k] for k in ("t", "N", "throttle", "wg_dc", "p_amb", "T_amb", "p_ic")}, params


def test_another_engine_is_named_with_the_fit_commands_and_no_gain_as_cause(other):
    cols, _ = other
    data = loading.prepare(dict(cols), "other.csv")
    rep = report.build_report(extend.analyse(data), data)
    (m,) = [m for m in rep["model_structure"] if m.get("kind") == "different engine"]
    assert rep["model_structure"][0] is m  # its empirical fallback, if any, follows
    assert m["submodel"] == "boost" and m["against"] == "the shipped plant"
    assert m["bias"] > 10.0 and m["explained_share_nominal"] < engine.MIN_EXPLAINED
    assert m["commands"] == ["ecuboost fit other.csv -o MODEL.toml", "ecuboost analyze other.csv --model MODEL.toml"]
    assert not [e for e in rep["effects"] if e["supported"] and e["signal"] == "p_ic"]


def test_against_the_right_engine_nothing_is_different(other):
    cols, params = other
    data = loading.prepare(dict(cols), "other.csv")
    rep = report.build_report(extend.analyse(data, params), data)
    assert not [m for m in rep["model_structure"] if m.get("kind") == "different engine"]
    (n,) = [n for n in rep["nominal_errors"] if n["path"] == "boost"]
    assert abs(n["bias"]) < 1.0


def test_the_command_prints_different_engine_and_the_fit(tmp_path, other, capsys):
    path = tmp_path / "other.csv"
    write_measured(path, other[0])
    assert main(["analyze", str(path)]) == 0
    out = capsys.readouterr().out
    assert "model_structure: boost (p_ic): different engine" in out
    assert f"ecuboost fit {path} -o MODEL.toml" in out
    assert "gain_error on p_ic" not in out
