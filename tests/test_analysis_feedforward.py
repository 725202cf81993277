"""Closed-loop feedforward corrections: per map node with confidence, spool phases excluded, written with --cal-out."""

import json

import numpy as np
import pytest
import synthetic

from ecuboost.analysis import closed_loop, extend, loading, report
from ecuboost.analysis.effects.feedforward import NO_STEADY_SAMPLE
from ecuboost.analysis.feedforward import grid_weights, nearest_nodes
from ecuboost.calibration import load_calibration, write_calibration
from ecuboost.cli import main
from ecuboost.measured import write_measured
from oracles import ORACLES


def test_grid_weights_are_bilinear_hand_worked():
    nodes, weights = grid_weights(np.array([3250.0, 2000.0]), np.array([185.0, 170.0]),
                                  np.array([3000.0, 3500.0]), np.array([170.0, 180.0, 190.0]))
    # 3250 rpm is half way between the rows, 185 kPa half way between columns 180 and 190
    assert nodes[0].tolist() == [1, 2, 4, 5] and np.allclose(weights[0], 0.25)
    # below the axis: clamped onto the first row and column
    assert np.isclose(np.sum(weights[1][nodes[1] == 0]), 1.0)


def test_nearest_nodes_hand_worked():
    nodes = nearest_nodes(np.array([3240.0, 3260.0, 2000.0]), np.array([174.0, 176.0, 300.0]),
                          np.array([3000.0, 3500.0]), np.array([170.0, 180.0, 190.0]))
    # 3240 rpm is nearer the 3000 row, 3260 the 3500 row; 174 kPa nearer 170, 176 nearer 180; beyond: the edge
    assert nodes.tolist() == [0 * 3 + 0, 1 * 3 + 1, 0 * 3 + 2]


def test_a_node_the_pull_stops_short_of_is_its_own_bin_not_an_extrapolation():
    # 8 s at 20 Hz from 3000 to 3360 rpm on target; the feedback share steps from 0 to -1.3 % at 3150 rpm
    rng = np.random.default_rng(2)
    t = np.arange(0.0, 8.0, 0.05)
    N = 3000.0 + 45.0 * t
    u_ff = 52.0 - 0.02 * (N - 3000.0)
    u_fb = np.where(N < 3150.0, 0.0, -1.3) + rng.normal(0.0, 0.3, t.size)
    cols = {"t": t, "N": N, "wg_dc": u_ff + u_fb, "u_ff": u_ff, "p_ref": np.full(t.size, 170.0),
            "p_ic": 170.0 + rng.normal(0.0, 0.3, t.size), "p_amb": np.full(t.size, 100.0),
            "T_amb": np.full(t.size, 293.0), "throttle": np.full(t.size, 100.0)}
    cal = synthetic.static_calibration()

    def bins_of(columns):
        """Bins by speed and the submodel's usable samples of an analysis of ``columns``."""
        analysis = extend.analyse(loading.prepare(columns, "short pull"), calibration=cal)
        (f,) = [f for f in analysis.findings if f.name == "feedforward_error"]
        return {b["N_rpm"]: b for b in f.parameters["bins"]}, analysis.submodels["feedforward"], f

    bins, sub, f = bins_of(cols)
    assert set(bins) == {3000.0, 3500.0} and not f.supported
    for node, nearest in ((3000.0, N < 3250.0), (3500.0, N >= 3250.0)):
        assert bins[node]["samples_s"] == pytest.approx(np.sum(sub.train & nearest) / 20.0)
    # the map 1 % lower over the samples nearest 3500 rpm (the logged duty the same): that bin's correction
    # rises by 1 %, the 3000 rpm one, fitted on its own samples, does not move
    lowered, _, _ = bins_of(dict(cols, u_ff=np.where(N >= 3250.0, u_ff - 1.0, u_ff)))
    assert lowered[3500.0]["correction_pct"] - bins[3500.0]["correction_pct"] == pytest.approx(1.0, abs=1e-9)
    assert lowered[3000.0]["correction_pct"] == pytest.approx(bins[3000.0]["correction_pct"], abs=1e-9)


@pytest.mark.parametrize("N_rpm, p_ref_kPa", [(3000.0, 170.0), (4500.0, 150.0), (5500.0, 180.0)])
def test_the_duty_the_model_s_closed_loop_holds_is_the_one_bisection_finds_open_loop(N_rpm, p_ref_kPa):
    params, cal = synthetic.load_plant_parameters(), synthetic.static_calibration()
    held, holds = closed_loop.node_duty(params, cal, N_rpm, p_ref_kPa, 100.0, 101.3, 298.0)
    bisected = synthetic.matched_calibration(params, cal, {N_rpm: (p_ref_kPa,)})
    i, j = list(cal.ff_N).index(N_rpm), list(cal.ff_p_ref).index(p_ref_kPa)
    assert holds and held == pytest.approx(bisected.ff_duty[i][j], abs=0.05)


def test_a_node_the_model_cannot_hold_takes_the_duty_limit():
    # 2500 rpm cannot reach 180 kPa with the duty at its top; 5500 rpm overshoots 110 kPa with the duty at its bottom
    params, cal = synthetic.load_plant_parameters(), synthetic.static_calibration()
    assert closed_loop.node_duty(params, cal, 2500.0, 180.0, 100.0, 101.3, 298.0) == (cal.u_hi, False)
    assert closed_loop.node_duty(params, cal, 5500.0, 110.0, 100.0, 101.3, 298.0) == (cal.u_lo, False)
    ny = len(cal.ff_p_ref)
    nodes = [list(cal.ff_N).index(2500.0) * ny + list(cal.ff_p_ref).index(p) for p in (150.0, 180.0)]
    matched, held = closed_loop.matched_map(params, cal, nodes, {n: 100.0 for n in nodes}, 101.3, 298.0)
    assert held == 0 and matched.ff_duty[list(cal.ff_N).index(2500.0)][list(cal.ff_p_ref).index(180.0)] == cal.u_hi


def test_a_clean_pull_names_no_correction_and_reports_no_bin_supported():
    cols, truth, cal = synthetic.generate_pull(9513, {}, duration_s=10.0, fs_hz=5.0)
    data = loading.prepare(cols, "clean pull")
    analysis = extend.analyse(data, calibration=cal)
    (f,) = [f for f in analysis.findings if f.name == "feedforward_error"]
    assert not f.supported
    assert any(b["supported"] for b in f.parameters["bins"])  # bins whose own interval and samples suffice
    bins = [b for e in report.build_report(analysis, data)["effects"] if e["name"] == "feedforward_error"
            for b in e["parameters"]["bins"]]
    assert bins and not any(b["supported"] for b in bins)
    assert all(b["note"].startswith("no correction named") or b["note"] in (
        "not enough samples", "confidence interval too wide", NO_STEADY_SAMPLE) for b in bins)
    assert all(abs(b["correction_pct"]) < 1.0 for b in bins)


@pytest.fixture(scope="module")
def pull():
    """A 12 s closed-loop pull at 10 Hz with jittered timestamps and a hidden correction at every speed row."""
    rng = np.random.default_rng(5)
    cal = load_calibration()
    effects = {"feedforward_error": ORACLES["feedforward_error"].draw(rng, None, cal.ff_N, magnitude_pct=(2.5, 4.0), smooth=True)}
    return synthetic.generate_pull(41, effects, duration_s=12.0, fs_hz=10.0)


def test_a_short_sparse_pull_gives_the_correction_per_speed_with_confidence(pull):
    cols, truth, cal = pull
    assert set(cols) == set(synthetic.ECU_COLUMNS)
    analysis = extend.analyse(loading.prepare(cols, "pull"), calibration=cal)
    found = {f.name: f for f in analysis.findings if f.supported}
    assert set(found) == {"feedforward_error"}, {n: f.parameters for n, f in found.items()}
    f = found["feedforward_error"]
    assert ORACLES["feedforward_error"].matches(truth["feedforward_error"], f.parameters, 10.0), f.parameters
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
