"""The commented calibration writer: what load_calibration reads back is what was meant."""

import tomllib

import pytest

from ecuboost.calibration import load_calibration
from ecuboost.tuning.calfile import render, rounded, write_tuned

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
    assert "# Kp0 = 2*T*zeta/((lambda+delay)*K) [%/kPa]\nKp = { N = [2000.0, 3500.0, 5000.0]" in text
    assert tomllib.loads(text) == rounded(_tuned())


def test_duty_rows_are_labelled_with_their_speed():
    text = render(rounded(_tuned()), [])
    rows = [line for line in text.splitlines() if line.strip().startswith("[") and "rpm" in line]
    N = controller_calibration().ff_N
    assert len(rows) == len(N) and rows[0].endswith(f"# {N[0]:g} rpm")


def test_invalid_calibration_is_not_written(tmp_path):
    d = _tuned()
    d["gain_schedule"]["e2"] = 0.0
    with pytest.raises(ValueError, match="gain_schedule.e2"):
        write_tuned(d, tmp_path / "bad.toml", [])
    assert not (tmp_path / "bad.toml").exists()
