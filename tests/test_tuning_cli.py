"""``ecuboost tune`` on the plant simulator: a calibration the controller loads, and the report."""

import json

import pytest

from ecuboost.calibration import load_calibration
from ecuboost.cli import main
from ecuboost.controller import Controller


@pytest.fixture(scope="module")
def tuned(tmp_path_factory):
    """Run one short tune (two speeds, no studies) and return its output paths."""
    out = tmp_path_factory.mktemp("tune")
    code = main(["tune", "--plant", "sim", "--speeds", "3500,5000", "--lambda", "1.7", "--no-studies",
                 "-o", str(out / "cal.toml"), "--report", str(out / "report")])
    return code, out


def test_writes_a_calibration_the_controller_loads(tuned):
    code, out = tuned
    assert code == 0
    cal = load_calibration(out / "cal.toml")
    assert cal.Kp.N == (3500.0, 5000.0) and cal.ff_N == (3500.0, 5000.0)
    assert all(v > 0 for v in cal.Kp.value + cal.Ki.value + cal.Kd.value)
    assert cal.kp_beta == 1.0
    u = Controller(cal).step(160.0, 160.0, 4000.0)
    assert 0.0 < u < 100.0
    assert (out / "cal.toml").read_text().startswith("# ecuboost calibration written by `ecuboost tune`")


def test_report_has_the_table_plots_and_results(tuned):
    _, out = tuned
    report = (out / "report" / "report.md").read_text()
    assert "| N [rpm] | K [kPa/%] | ζ | T [s]" in report
    assert (out / "report" / "step_3500rpm.png").stat().st_size > 1000
    assert (out / "report" / "closed_loop.png").stat().st_size > 1000
    results = json.loads((out / "report" / "results.json").read_text())
    assert results["lambda_s"] == 1.7
    gains = results["speeds"][0]["gains"]
    model = results["speeds"][0]["model"]
    assert gains["Ki"] == pytest.approx(1 / ((1.7 + model["delay_s"]) * model["K"]))
    assert all(s["verification"][d]["overshoot_kPa"] >= 0 for s in results["speeds"] for d in ("up", "down"))
    down = results["speeds"][0]["verification"]["down"]
    assert (down["r0_kPa"], down["r1_kPa"]) == (results["speeds"][0]["r1_kPa"], results["speeds"][0]["r0_kPa"])


def test_bus_plant_without_a_plant_peer_is_a_clear_error(tmp_path, capsys):
    args = ["tune", "--plant", "bus", "--interface", "virtual", "--channel", "no-plant-here", "--speeds", "3000"]
    assert main(args + ["-o", str(tmp_path / "c.toml")]) == 2
    assert "no valid EngineSensors" in capsys.readouterr().err
    assert not (tmp_path / "c.toml").exists()


@pytest.mark.parametrize("bad", [["--speeds", "5000:2000:500"], ["--lambda", "fast"]])
def test_bad_arguments_are_rejected(bad, tmp_path):
    with pytest.raises(SystemExit):
        main(["tune", *bad, "-o", str(tmp_path / "c.toml")])


def test_scheduler_option_defaults_to_a_local_cluster():
    import argparse

    from ecuboost.cli import tune

    parser = argparse.ArgumentParser()
    tune.add_arguments(parser)
    assert parser.parse_args(["-o", "c.toml", "--scheduler"]).scheduler == "local"
    assert parser.parse_args(["-o", "c.toml", "--scheduler", "tcp://h:8786"]).scheduler == "tcp://h:8786"
    assert parser.parse_args(["-o", "c.toml"]).scheduler is None


@pytest.fixture(scope="module")
def studied(tmp_path_factory):
    """Run the tune with every study (--exhaustive) at one speed; return the output directory."""
    out = tmp_path_factory.mktemp("tune_studies")
    assert main(["tune", "--plant", "sim", "--speeds", "3000", "--lambda", "1.3", "--exhaustive",
                 "-o", str(out / "cal.toml"), "--report", str(out / "report")]) == 0
    return out


def test_the_default_tune_ships_the_integral_structure_and_its_standing_error_study(tmp_path):
    assert main(["tune", "--plant", "sim", "--speeds", "4000", "--lambda", "1.3",
                 "-o", str(tmp_path / "cal.toml"), "--report", str(tmp_path / "report")]) == 0
    cal = load_calibration(tmp_path / "cal.toml")
    assert cal.int_enabled and "i_band_kPa" not in cal.to_dict()["pid"]
    assert cal.adapt_enabled and cal.adapt_settle_s == 1.0 and cal.adapt_band_rpm == 100.0
    assert cal.i_lead_s.value[0] > 0.0
    results = json.loads((tmp_path / "report" / "results.json").read_text())
    assert set(results["studies"]) == {"limit", "standing"}
    standing = results["studies"]["standing"]
    assert standing["candidates"] == ["[integral]"] and standing["adopted"] == 0
    summary = standing["results"][0]["summary"]
    assert {row["N_rpm"] for row in summary} == {4000.0} and {row["adaptation"] for row in summary} == {False, True}
    report = (tmp_path / "report" / "report.md").read_text()
    assert "## Standing-error study" in report and "## Plant variations" in report


def test_the_studies_are_reported_with_their_rows(studied):
    from ecuboost.tuning import studies

    report = (studied / "report" / "report.md").read_text()
    for title in ("## Physical limit of the up step", "## Integrator band", "## Kp schedule", "ratio to the physical",
                  "## Feedforward error", "## Feedforward adaptation", "## Plant variations",
                  "## Standing-error study"):
        assert title in report
    results = json.loads((studied / "report" / "results.json").read_text())
    found = results["studies"]
    always = {"lambda", "limit", "i_band", "schedule", "ff_error", "adaptation", "standing"}
    assert always <= set(found) <= always | {"speed_band"}     # speed_band: where the adaptation misses its target
    limit = dict(zip(found["limit"]["rows"][0]["columns"], found["limit"]["rows"][0]["rows"][0]))
    up = results["speeds"][0]["verification"]["up"]
    assert limit["u_hi_s"] > 0 and up["rise_s"] >= limit["rise_s"] - 0.01
    assert {c["kp_beta_neg"] == c["kp_beta"] for c in found["schedule"]["candidates"]} == {True, False}
    tried, band = found["adaptation"]["candidates"], found["i_band"]
    assert len(tried) % len(studies.ADAPTATIONS) == 0
    assert tried[0]["i_band_kPa"] == (None if band["adopted"] is None else band["candidates"][band["adopted"]])
    per_error = found["ff_error"]["rows"][0]
    assert len(per_error["rows"]) == 2 * studies.REPETITIONS       # one speed, up and down each repetition
    cal = load_calibration(studied / "cal.toml")
    assert cal.kp_beta_neg == results["schedule"].get("kp_beta_neg", results["schedule"]["kp_beta"])
    assert bool(cal.adapt_enabled) == bool((results["feedforward_adaptation"] or {}).get("enabled"))
    standing = found["standing"]
    assert standing["candidates"] == ["integrator band", "[integral]"]
    assert bool(cal.int_enabled) == (standing["adopted"] == 1)
    misses = [result["misses"] for result in standing["results"]]
    assert misses[standing["adopted"]] == min(misses)
