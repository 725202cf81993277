"""The tuned calibration writer: rounded values, the header and the spec's comments, read back as meant."""

import tomllib

import pytest

from ecuboost.calibration import COMMENTS
from ecuboost.tuning.calfile import rounded, write_tuned

from calibrations import controller_calibration


def _tuned():
    """The test calibration with per-speed gain tables and awkward numbers, as a dict."""
    d = controller_calibration().to_dict()
    d["pid"]["Kp"] = {"N": [2000.0, 3500.0, 5000.0], "value": [1.23456789, 0.000123456789, 12.3456789]}
    d["pid"]["Ki"] = 0.3333333333
    d["notes"] = 'tuned "quoted", λ = 1.3 s'
    d["feedforward"]["duty"][0][1] = 12.345678
    return d


def test_round_trip_through_the_file(tmp_path):
    path = tmp_path / "cal.toml"
    loaded = write_tuned(_tuned(), path, ["header line one", "header line two"])
    assert loaded.Kp.value == (1.2346, 0.00012346, 12.346)
    assert loaded.Ki.value == (0.33333,)
    assert loaded.ff_duty[0][1] == 12.35
    assert loaded.notes == 'tuned "quoted", λ = 1.3 s'
    text = path.read_text()
    assert text.startswith("# header line one\n# header line two\n")
    assert tomllib.loads(text) == rounded(_tuned())


def test_every_key_and_section_carries_its_comment(tmp_path):
    path = tmp_path / "cal.toml"
    write_tuned(_tuned(), path, [])
    lines = path.read_text().splitlines()
    assert f"# {COMMENTS['pid.Kp']}" == lines[lines.index("[pid.Kp]") - 1]
    assert f"# {COMMENTS['pid.Ki']}" == lines[lines.index("Ki = 0.33333") - 1]
    assert f"# {COMMENTS['feedforward']}" == lines[lines.index("[feedforward]") - 1]
    assert "# duty that holds p_ref in steady state [%]" in lines


def test_invalid_calibration_is_not_written(tmp_path):
    d = _tuned()
    d["gain_schedule"]["e2"] = 0.0
    with pytest.raises(ValueError, match="gain_schedule.e2"):
        write_tuned(d, tmp_path / "bad.toml", [])
    assert not (tmp_path / "bad.toml").exists()
