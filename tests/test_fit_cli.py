"""`ecuboost fit` end to end on hidden-engine logs: the model file runs everywhere; bad records stop with one line."""

import json

import numpy as np
import pytest

from ecuboost.cli import main
from ecuboost.fit import estimate
from ecuboost.measured import write_measured
from ecuboost.plant import load_plant_parameters

import hidden_engine

SCENARIOS = load_plant_parameters().sources[0].replace("plant.toml", "scenarios")


@pytest.fixture(scope="module")
def pull_log(tmp_path_factory):
    """A 12 s closed-loop pull of a hidden engine, ECU columns at 10 Hz."""
    cols, z, noise = hidden_engine.record(3, "pull", duration_s=12.0, fs_hz=10.0)
    path = tmp_path_factory.mktemp("fit") / "pull.csv"
    write_measured(path, cols)
    return path


@pytest.fixture(scope="module")
def fitted(pull_log, tmp_path_factory):
    """The fit of the pull: (exit code, model path, JSON report, stdout)."""
    out = tmp_path_factory.mktemp("fitted")
    import contextlib
    import io

    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        code = main(["fit", str(pull_log), "-o", str(out / "model.toml"), "--json", str(out / "fit.json"),
                     "--report", str(out / "report")])
    report = json.loads((out / "fit.json").read_text()) if (out / "fit.json").exists() else None
    return code, out / "model.toml", report, buffer.getvalue(), out


def test_fit_writes_a_plant_file_with_intervals(fitted):
    code, model, report, stdout, out = fitted
    assert code == 0
    plant = load_plant_parameters(model)
    text = model.read_text()
    assert "95 % interval" in text and "pull.csv" in text
    rows = {r["name"]: r for r in report["parameters"]}
    for name, row in rows.items():
        if row["identified"]:
            lo, hi = row["interval95"]
            assert lo <= row["value"] <= hi
            assert plant[row["keys"][0]] != load_plant_parameters()[row["keys"][0]]
        else:
            assert f"{name}: not identified by this record, kept at" in stdout
    assert not rows["intake_volume"]["identified"]  # a pull's boost does not see the intake volumes
    assert (out / "report" / "report.md").exists() and (out / "report" / "fit.png").exists()


def test_fit_predicts_held_out_boost_better_than_nominal_and_baseline(fitted):
    _, _, report, _, _ = fitted
    p_ic = report["outputs"]["p_ic"]
    assert p_ic["fit_heldout"]["rms"] < 0.2 * p_ic["nominal_heldout"]["rms"]
    assert p_ic["fit_heldout"]["rms"] <= p_ic["baseline_heldout"]["rms"]


def test_model_runs_in_sim_and_analyze(fitted, pull_log, tmp_path):
    _, model, _, _, _ = fitted
    assert main(["sim", "--scenario", f"{SCENARIOS}/duty_steps.toml", "--model", str(model),
                 "-o", str(tmp_path / "sim.csv")]) == 0
    assert main(["analyze", str(pull_log), "--model", str(model), "--json", str(tmp_path / "a.json")]) == 0


def write(path, t, **columns):
    write_measured(path, dict(t=t, **columns))
    return path


def one_error_line(capsys):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    return err[0]


def test_too_short_record_is_refused(tmp_path, capsys):
    t = np.arange(0, 4.0, 0.1)
    log = write(tmp_path / "short.csv", t, N=np.full(t.size, 3000.0), wg_dc=40 + 10 * (t > 2), p_ic=150 + t)
    assert main(["fit", str(log), "-o", str(tmp_path / "m.toml")]) == 2
    assert "short.csv" in one_error_line(capsys) and not (tmp_path / "m.toml").exists()


def test_record_without_excitation_is_refused(tmp_path, capsys):
    rng = np.random.default_rng(0)
    t = np.arange(0, 12.0, 0.1)
    log = write(tmp_path / "flat.csv", t, N=np.full(t.size, 800.0), wg_dc=np.full(t.size, 0.0),
                throttle=np.full(t.size, 5.0), p_ic=101.3 + 0.3 * rng.standard_normal(t.size))
    assert main(["fit", str(log), "-o", str(tmp_path / "m.toml")]) == 2
    line = one_error_line(capsys)
    assert "flat.csv" in line and "no parameter identified: neither duty, speed nor throttle moves" in line
    assert not (tmp_path / "m.toml").exists()


def test_record_without_duty_names_the_column(tmp_path, capsys):
    t = np.arange(0, 12.0, 0.1)
    log = write(tmp_path / "noduty.csv", t, N=np.full(t.size, 3000.0), p_ic=150 + t)
    assert main(["fit", str(log), "-o", str(tmp_path / "m.toml")]) == 2
    assert "'wg_dc'" in one_error_line(capsys)


def test_fit_that_does_not_converge_writes_nothing_unless_forced(pull_log, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(estimate, "START_EVALUATIONS", 1)
    monkeypatch.setattr(estimate, "MAX_EVALUATIONS", 1)
    assert main(["fit", str(pull_log), "-o", str(tmp_path / "m.toml")]) == 2
    line = capsys.readouterr().err
    assert "did not converge" in line and "best point reached" in line and not (tmp_path / "m.toml").exists()
    assert main(["fit", str(pull_log), "-o", str(tmp_path / "m.toml"), "--force"]) == 0
    load_plant_parameters(tmp_path / "m.toml")


def test_an_mhd_log_is_fitted_through_its_builtin_map(tmp_path):
    """The pull as a BMW MHD logger writes it (gauge bar, degC, its header and preamble), read by the built-in map."""
    cols, _, _ = hidden_engine.record(3, "pull", duration_s=12.0, fs_hz=10.0)
    header = ("Time,RPM (RPM),Boost (Bar),Boost target (Bar),Amb pressure (Bar),IAT (*C),WGDC After PID (%),"
              "WGDC Base Value (%),Throttle Position,Accel Ped. Pos. (%)")
    rows = [f"{t:.3f},{N:.0f},{(p - a) / 100:.4f},{(r - a) / 100:.4f},{a / 100:.4f},{T - 273.15:.1f},{u:.2f},"
            f"{u:.1f},{th:.1f},100"
            for t, N, p, r, a, T, u, th in zip(cols["t"], cols["N"], cols["p_ic"], cols["p_ref"], cols["p_amb"],
                                                cols["T_amb"], cols["wg_dc"], cols["throttle"])]
    log = tmp_path / "mhd.csv"
    log.write_text("#Ecu PRGID: TEST\n#Logger: MHD\n" + header + "\n" + "\n".join(rows) + "\n")
    assert main(["fit", str(log), "-o", str(tmp_path / "m.toml"), "--json", str(tmp_path / "f.json")]) == 0
    report = json.loads((tmp_path / "f.json").read_text())
    assert report["outputs"]["p_ic"]["fit_heldout"]["rms"] < 0.2 * report["outputs"]["p_ic"]["nominal_heldout"]["rms"]
    load_plant_parameters(tmp_path / "m.toml")
