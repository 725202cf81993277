"""Calibration files: the shipped default is usable, files round trip, and every kind of mistake names key and file."""

import copy
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from ecuboost.calibration import Calibration, Gain, default_calibration_path, load_calibration, write_calibration
from ecuboost.calibration.reference import with_table
from ecuboost.errors import CalibrationError
from ecuboost.tomlfile import toml_text
from ecuboost.sim.scenario import load_scenario
from ecuboost.sim.schedule import INPUT_NAMES

from calibrations import CONTROLLER_CAL_PATH, controller_calibration


def fixture_dict():
    """Return the controller test calibration in file layout."""
    return controller_calibration().to_dict()


def closed_loop_speeds():
    """Engine speeds (rpm) of the shipped closed-loop scenarios (they run on the shipped default)."""
    speeds = set()
    for path in sorted((resources.files("ecuboost") / "data" / "scenarios").iterdir()):
        scenario = load_scenario(path)
        if scenario.mode == "closed_loop":
            speeds.update(float(N) for N in scenario.schedule.values[:, INPUT_NAMES.index("N")])
    return speeds


def test_shipped_default_is_a_usable_calibration():
    # Whatever `ecuboost tune` ships: it validates, holds duty in % with the documented 0 % fail-safe,
    # its feedforward asks more duty for more boost, and its tables cover the speeds it is run at.
    cal = load_calibration(default_calibration_path())
    assert cal.source.endswith("default_cal.toml") and load_calibration().to_dict() == cal.to_dict()
    assert (cal.u_lo, cal.u_hi, cal.failsafe_duty) == (0.0, 100.0, 0.0)
    assert len(cal.ff_duty) == len(cal.ff_N) and all(len(row) == len(cal.ff_p_ref) for row in cal.ff_duty)
    for row in cal.ff_duty:
        assert np.all(np.diff(row) >= 0.0) and row[-1] > row[0]
    speeds = closed_loop_speeds()
    assert speeds and all(cal.ff_N[0] <= N <= cal.ff_N[-1] for N in speeds)
    for gain in (cal.Kp, cal.Ki, cal.Kd, cal.Tf):
        assert gain.is_scalar or all(gain.N[0] <= N <= gain.N[-1] for N in speeds)


def test_round_trip_through_a_file_keeps_every_value(tmp_path):
    cal = controller_calibration().updated({"pid": {"Ki": {"N": [1500.0, 6000.0], "value": [0.4, 0.7]}}})
    path = write_calibration(cal, tmp_path / "sub" / "tuned.toml")
    again = load_calibration(path)
    assert again.to_dict() == cal.to_dict()
    assert again.Ki == Gain((1500.0, 6000.0), (0.4, 0.7))
    assert again.source == str(path)


def test_writing_an_invalid_mapping_is_refused_and_writes_nothing(tmp_path):
    d = fixture_dict()
    d["pid"]["u_lo"] = 100.0
    with pytest.raises(CalibrationError, match="pid.u_lo"):
        write_calibration(d, tmp_path / "bad.toml")
    assert not (tmp_path / "bad.toml").exists()


def test_integers_are_accepted_as_numbers():
    d = fixture_dict()
    d["pid"]["Kp"] = 2
    assert Calibration.from_dict(d, "x.toml").Kp == Gain((), (2.0,))


def edit(path, value):
    """Return a function that sets (or, for value=KeyError, deletes) the dotted key ``path`` in a mapping."""
    def apply(d):
        *parents, last = path.split(".")
        node = d
        for key in parents:
            node = node[key]
        if value is KeyError:
            del node[last]
        else:
            node[last] = value
    return apply


CASES = [
    (edit("Ts", KeyError), "Ts", "missing"),
    (edit("pid.Kd", KeyError), "pid.Kd", "missing"),
    (edit("protection", KeyError), "protection", "missing"),
    (edit("pid.Kq", 1.0), "pid.Kq", "unknown"),
    (edit("extra", 1.0), "extra", "unknown"),
    (edit("Ts", 0.0), "Ts", "> 0"),
    (edit("Ts", "fast"), "Ts", "number"),
    (edit("Ts", True), "Ts", "number"),
    (edit("Ts", float("nan")), "Ts", "finite"),
    (edit("pid.Kp", -1.0), "pid.Kp", ">= 0"),
    (edit("pid.Ki", -0.1), "pid.Ki", ">= 0"),
    (edit("pid.Tf", -0.01), "pid.Tf", ">= 0"),
    (edit("pid.Kd", {"N": [1000.0, 3000.0], "value": [0.1, -0.1]}), "pid.Kd.value[1]", ">= 0"),
    (edit("pid.Kd", {"N": [3000.0, 1000.0], "value": [0.1, 0.1]}), "pid.Kd.N", "unsorted"),
    (edit("pid.Kd", {"N": [1000.0, 1000.0], "value": [0.1, 0.1]}), "pid.Kd.N", "duplicate"),
    (edit("pid.Kd", {"N": [1000.0, 3000.0], "value": [0.1]}), "pid.Kd.value", "entries"),
    (edit("pid.Kd", {"N": [1000.0], "value": [0.1], "x": 1}), "pid.Kd.x", "unknown"),
    (edit("pid.Kd", {"value": [0.1]}), "pid.Kd.N", "missing"),
    (edit("pid.beta_d", 1.5), "pid.beta_d", "<= 1"),
    (edit("pid.u_lo", 100.0), "pid.u_lo", "< pid.u_hi"),
    (edit("pid.u_lo", -5.0), "pid.u_lo", ">= 0"),
    (edit("pid.u_hi", 120.0), "pid.u_hi", "<= 100"),
    (edit("feedforward_adaptation", {"limit_pct": 150.0}), "feedforward_adaptation.limit_pct", "<= 100"),
    (edit("feedforward_adaptation", {"settle_s": -1.0}), "feedforward_adaptation.settle_s", ">= 0"),
    (edit("integral", {"enabled": "yes"}), "integral.enabled", "true or false"),
    (edit("integral", {"ki_e2_kPa": 4.0}), "integral.ki_e2_kPa", "> integral.ki_e1_kPa"),
    (edit("integral", {"ki_beta": -1.0}), "integral.ki_beta", ">= 0"),
    (edit("integral", {"limit_pct": 101.0}), "integral.limit_pct", "<= 100"),
    (edit("integral", {"limit_rel": -0.1}), "integral.limit_rel", ">= 0"),
    (edit("integral", {"lead_s": -0.1}), "integral.lead_s", ">= 0"),
    (edit("integral", {"ki_after_s": -0.1}), "integral.ki_after_s", ">= 0"),
    (edit("integral", {"band": 1.0}), "integral.band", "unknown"),
    (edit("gain_schedule.e2", 10.0), "gain_schedule.e2", "> gain_schedule.e1"),
    (edit("gain_schedule.e2", 5.0), "gain_schedule.e2", "> gain_schedule.e1"),
    (edit("gain_schedule.e1", -1.0), "gain_schedule.e1", ">= 0"),
    (edit("gain_schedule.kp_beta", -2.0), "gain_schedule.kp_beta", ">= 0"),
    (edit("gain_schedule.kp_beta_neg", -0.5), "gain_schedule.kp_beta_neg", ">= 0"),
    (edit("gain_schedule.kp_beta_neg", "slow"), "gain_schedule.kp_beta_neg", "number"),
    (edit("feedforward_adaptation", {"enabled": 1}), "feedforward_adaptation.enabled", "true or false"),
    (edit("feedforward_adaptation", {"rate_per_s": 101.0}), "feedforward_adaptation.rate_per_s", "<= 1/Ts (100.0)"),
    (edit("feedforward_adaptation", {"rate_per_s": -0.1}), "feedforward_adaptation.rate_per_s", ">= 0"),
    (edit("feedforward_adaptation", {"band_kPa": 0.0}), "feedforward_adaptation.band_kPa", "> 0"),
    (edit("feedforward_adaptation", {"limit_pct": -1.0}), "feedforward_adaptation.limit_pct", ">= 0"),
    (edit("feedforward_adaptation", {"limit_pct": float("inf")}), "feedforward_adaptation.limit_pct", "finite"),
    (edit("feedforward_adaptation", {"rate": 1.0}), "feedforward_adaptation.rate", "unknown"),
    (edit("feedforward_adaptation", True), "feedforward_adaptation", "table"),
    (edit("feedforward.p_ref", [100.0, 160.0, 130.0, 190.0, 220.0]), "feedforward.p_ref", "unsorted"),
    (edit("feedforward.N", [1500.0, 2500.0, 2500.0, 4500.0, 6000.0]), "feedforward.N", "duplicate"),
    (edit("feedforward.N", []), "feedforward.N", "non-empty"),
    (edit("feedforward.duty", [[0.0] * 5] * 4), "feedforward.duty", "one row per feedforward.N"),
    (edit("feedforward.duty", [[0.0] * 5] * 4 + [[0.0] * 4]), "feedforward.duty[4]", "columns"),
    (edit("feedforward.duty", [[0.0] * 5] * 4 + [[0.0, 0.0, 120.0, 0.0, 0.0]]), "feedforward.duty[4][2]", "<= pid.u_hi (100.0)"),
    (edit("feedforward.duty", "flat"), "feedforward.duty", "one row"),
    (edit("protection.failsafe_duty", -5.0), "protection.failsafe_duty", ">= pid.u_lo (0.0)"),
    (edit("protection.overboost_hyst_kPa", -1.0), "protection.overboost_hyst_kPa", ">= 0"),
    (edit("protection.y_valid_kPa", [400.0, 20.0]), "protection.y_valid_kPa", "lo < hi"),
    (edit("protection.N_valid_rpm", [500.0]), "protection.N_valid_rpm", "lo < hi"),
    (edit("protection.r_valid_kPa", 90.0), "protection.r_valid_kPa", "list"),
    (edit("notes", 3), "notes", "string"),
    (edit("pid", 3.0), "pid", "table"),
]


@pytest.mark.parametrize(("change", "key", "words"), CASES, ids=[c[1] + ":" + c[2] for c in CASES])
def test_each_mistake_is_an_error_naming_the_key_and_the_file(tmp_path, change, key, words):
    d = copy.deepcopy(fixture_dict())
    change(d)
    with pytest.raises(CalibrationError) as info:
        Calibration.from_dict(d, "cals/wrong.toml")
    message = str(info.value)
    assert message.startswith(f"cals/wrong.toml: {key}: "), message
    assert words in message


def test_file_errors_name_the_file(tmp_path):
    missing = tmp_path / "nope.toml"
    with pytest.raises(CalibrationError, match="nope.toml: no such"):
        load_calibration(missing)
    broken = tmp_path / "broken.toml"
    broken.write_text("Ts = = 0.01\n")
    with pytest.raises(CalibrationError, match="broken.toml: not valid TOML"):
        load_calibration(broken)
    typo = tmp_path / "typo.toml"
    text = CONTROLLER_CAL_PATH.read_text().replace("kp_beta", "kp_betta")
    typo.write_text(text)
    with pytest.raises(CalibrationError, match=r"typo.toml: gain_schedule.kp_beta: missing"):
        load_calibration(typo)


def test_calibration_is_frozen():
    cal = controller_calibration()
    with pytest.raises(AttributeError):
        cal.Ts = 0.02


def test_numpy_numbers_and_tuples_are_accepted_and_written_as_plain_toml(tmp_path):
    d = fixture_dict()
    d["pid"]["Kp"] = np.float64(1.25)
    d["pid"]["Ki"] = {"N": (1500.0, 4000.0), "value": np.array([0.25, 0.5]).tolist()}
    d["gain_schedule"]["e1"] = np.int64(4)
    again = load_calibration(write_calibration(d, tmp_path / "np.toml"))
    assert (again.Kp.value, again.Ki.N, again.e1) == ((1.25,), (1500.0, 4000.0), 4.0)


def test_kp_beta_neg_defaults_to_kp_beta_and_is_written_only_when_it_differs(tmp_path):
    cal = controller_calibration()
    assert cal.kp_beta_neg == cal.kp_beta == 2.0
    assert "kp_beta_neg" not in cal.to_dict()["gain_schedule"]
    assert cal.updated({"gain_schedule": {"kp_beta": 3.0}}).kp_beta_neg == 3.0
    asym = cal.updated({"gain_schedule": {"kp_beta_neg": 0.5}})
    again = load_calibration(write_calibration(asym, tmp_path / "asym.toml"))
    assert (again.kp_beta, again.kp_beta_neg) == (2.0, 0.5)
    assert again.to_dict()["gain_schedule"]["kp_beta_neg"] == 0.5


def test_the_docs_table_is_the_one_generated_from_the_spec():
    docs = (Path(__file__).resolve().parent.parent / "docs" / "controller.md").read_text()
    assert with_table(docs) == docs
    assert "| `[gain_schedule] kp_beta_neg` | — | = `gain_schedule.kp_beta` | ≥ 0 |" in docs


def test_adaptation_section_is_optional_off_by_default_and_written_only_when_set(tmp_path):
    cal = controller_calibration()
    assert (cal.adapt_enabled, cal.adapt_rate_per_s, cal.adapt_band_kPa, cal.adapt_limit_pct) == (False, 0.2, 3.0, 10.0)
    assert "feedforward_adaptation" not in cal.to_dict()
    on = cal.updated({"feedforward_adaptation": {"enabled": True, "limit_pct": 6.0}})
    again = load_calibration(write_calibration(on, tmp_path / "adapt.toml"))
    assert again.to_dict()["feedforward_adaptation"] == {"enabled": True, "limit_pct": 6.0}
    assert (again.adapt_enabled, again.adapt_limit_pct, again.adapt_band_kPa) == (True, 6.0, 3.0)


@pytest.mark.parametrize(("slot", "value", "key"), [("U_HI", 120.0, "pid.u_hi"), ("U_LO", -5.0, "pid.u_lo"),
                                                    ("FAILSAFE", 101.0, "protection.failsafe_duty")])
def test_a_duty_outside_0_to_100_is_refused_over_xcp_too(slot, value, key):
    from ecuboost.controller.layout import HEADER_NAMES, pack
    from ecuboost.hil.xcpmemory import unpack

    cal = controller_calibration()
    params = pack(cal)
    params[HEADER_NAMES.index(slot)] = value
    with pytest.raises(CalibrationError, match=rf"^XCP: {key}: "):
        unpack(params, cal)


def test_a_file_with_a_duty_beyond_100_stops_the_command_with_one_line(tmp_path, capsys):
    from ecuboost.cli import main

    doc = controller_calibration().to_dict()
    doc["pid"]["u_hi"] = 120.0
    bad = tmp_path / "bad.toml"
    bad.write_text(toml_text(doc, {}, []))
    assert main(["a2l", "--cal", str(bad), "-o", str(tmp_path / "ecu.a2l")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{bad}: pid.u_hi: must be <= 100" in err[0]
    assert not (tmp_path / "ecu.a2l").exists()
