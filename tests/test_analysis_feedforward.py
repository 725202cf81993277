"""Closed-loop feedforward corrections: per map node with confidence, spool phases excluded, written with --cal-out."""

import json

import numpy as np
import pytest
import synthetic

from ecuboost.analysis import extend, loading
from ecuboost.analysis.effects import EFFECTS
from ecuboost.analysis.submodels import grid_weights
from ecuboost.calibration import load_calibration, write_calibration
from ecuboost.cli import main
from ecuboost.measured import write_measured


def test_grid_weights_are_bilinear_hand_worked():
    nodes, weights = grid_weights(np.array([3250.0, 2000.0]), np.array([185.0, 170.0]),
                                  np.array([3000.0, 3500.0]), np.array([170.0, 180.0, 190.0]))
    # 3250 rpm is half way between the rows, 185 kPa half way between columns 180 and 190
    assert nodes[0].tolist() == [1, 2, 4, 5] and np.allclose(weights[0], 0.25)
    # below the axis: clamped onto the first row and column
    assert np.isclose(np.sum(weights[1][nodes[1] == 0]), 1.0)


@pytest.fixture(scope="module")
def pull():
    """A 12 s closed-loop pull at 10 Hz with jittered timestamps and a hidden correction at every speed row."""
    rng = np.random.default_rng(5)
    cal = load_calibration()
    effects = {"feedforward_error": EFFECTS["feedforward_error"].draw(rng, None, cal.ff_N, magnitude_pct=(2.5, 4.0), smooth=True)}
    return synthetic.generate_pull(41, effects, duration_s=12.0, fs_hz=10.0)


def test_a_short_sparse_pull_gives_the_correction_per_speed_with_confidence(pull):
    cols, truth, cal = pull
    assert set(cols) == set(synthetic.ECU_COLUMNS)
    analysis = extend.analyse(loading.prepare(cols, "pull"), calibration=cal)
    found = {f.name: f for f in analysis.findings if f.supported}
    assert set(found) == {"feedforward_error"}, {n: f.parameters for n, f in found.items()}
    f = found["feedforward_error"]
    assert EFFECTS["feedforward_error"].matches(truth["feedforward_error"], f.parameters, 10.0), f.parameters
    assert all(b["ci95_pct"] > 0 for b in f.parameters["bins"])
    assert f.evidence["spool_s"] >= 0.0


def test_cal_out_writes_only_the_supported_nodes(tmp_path, pull):
    cols, truth, cal = pull
    data, cal_in, cal_out, rep = (tmp_path / n for n in ("pull.csv", "ecu.toml", "corrected.toml", "r.json"))
    write_measured(data, cols)
    write_calibration(cal, cal_in)
    assert main(["analyze", str(data), "--cal", str(cal_in), "--cal-out", str(cal_out), "--json", str(rep),
                 "--report", str(tmp_path / "rep")]) == 0
    bins = {(b["N_rpm"], b["p_ref_kPa"]): b for e in json.loads(rep.read_text())["effects"]
            if e["name"] == "feedforward_error" for b in e["parameters"]["bins"]}
    before, after = np.array(cal.ff_duty), np.array(load_calibration(cal_out).ff_duty)
    for i, N in enumerate(cal.ff_N):
        for j, p_ref in enumerate(cal.ff_p_ref):
            b = bins.get((N, p_ref))
            expected = before[i, j] + (b["correction_pct"] if b and b["supported"] else 0.0)
            assert after[i, j] == pytest.approx(expected, abs=0.006)
    assert any(b["supported"] for b in bins.values())
    assert (tmp_path / "rep" / "feedforward.png").is_file()


def test_cal_out_without_the_ecu_calibration_is_refused(tmp_path, pull, capsys):
    path = tmp_path / "pull.csv"
    write_measured(path, pull[0])
    assert main(["analyze", str(path), "--cal-out", str(tmp_path / "x.toml")]) == 2
    assert "--cal-out: needs --cal" in capsys.readouterr().err
    assert not (tmp_path / "x.toml").exists()
