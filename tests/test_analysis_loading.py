"""Input robustness of the analysis: units, NaNs, gaps, bad time, wrong extensions, missing columns, bus logs."""

import json

import can
import cantools
import numpy as np
import pytest

import synthetic

from ecuboost.analysis import loading
from ecuboost.can.database import default_dbc_path
from ecuboost.cli import main
from ecuboost.errors import DataFormatError
from ecuboost.measured import write_measured


@pytest.fixture(scope="module")
def record():
    """A short synthetic record with a hidden transport delay."""
    cols, _ = synthetic.generate(11, effects={"transport_delay": {"delay_s": 0.25}}, duration_s=60.0, fs_hz=80.0)
    return cols


@pytest.mark.parametrize("factor, unit", [(0.01, "bar"), (1000.0, "Pa")])
def test_pressures_in_bar_or_pa_are_converted_with_a_warning(record, factor, unit):
    cols = dict(record, p_wg=record["p_wg"] * factor)
    data = loading.prepare(cols, "x.csv")
    np.testing.assert_allclose(data["p_wg"], record["p_wg"])
    assert any("'p_wg'" in w and unit in w for w in data.warnings)


def test_pressure_magnitude_fitting_no_unit_is_refused(record):
    with pytest.raises(DataFormatError, match="'p_ac'.*fits none"):
        loading.prepare(dict(record, p_ac=record["p_ac"] * 20.0), "x.csv")


def test_nan_samples_are_interpolated_masked_and_reported(record):
    p = record["p_wg"].copy()
    p[100:110] = np.nan
    data = loading.prepare(dict(record, p_wg=p), "x.csv")
    assert np.isfinite(data["p_wg"]).all()
    assert not data.valid[100:110].any() and data.valid[:100].all()
    assert any("10 NaN samples" in w for w in data.warnings)


def test_time_gaps_are_resampled_and_masked(record):
    keep = np.r_[0:1000, 1100:record["t"].size]
    data = loading.prepare({k: v[keep] for k, v in record.items()}, "x.csv")
    assert len(data) == record["t"].size
    assert (~data.valid).sum() == 100 and not data.valid[1000:1100].any()
    assert any("resampled" in w for w in data.warnings)


def test_duplicate_time_in_a_csv_names_the_line(tmp_path, record):
    cols = {k: v[:50].copy() for k, v in record.items()}
    cols["t"][20] = cols["t"][19]
    path = tmp_path / "dup.csv"
    write_measured(path, cols)
    with pytest.raises(DataFormatError, match="line 22"):
        loading.load(path)


def test_extension_that_does_not_match_the_content_is_refused(tmp_path, record):
    csv_path = tmp_path / "data.csv"
    write_measured(csv_path, {k: v[:50] for k, v in record.items()})
    fake_blf = tmp_path / "data.blf"
    fake_blf.write_bytes(csv_path.read_bytes())
    with pytest.raises(DataFormatError, match="extension says blf but the content is a csv file"):
        loading.load(fake_blf)
    garbage = tmp_path / "garbage.csv"
    garbage.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(DataFormatError, match="extension says csv"):
        loading.load(garbage)


def test_missing_columns_name_the_unchecked_submodel_and_the_rest_is_analysed(tmp_path, record, capsys):
    path = tmp_path / "no_pos.csv"
    write_measured(path, {k: v for k, v in record.items() if k != "wg_pos"})
    out = tmp_path / "r.json"
    assert main(["analyze", str(path), "--json", str(out)]) == 0
    rep = json.loads(out.read_text())
    assert rep["coverage"]["position"] == {"checked": False, "missing_columns": ["wg_pos"]}
    assert rep["coverage"]["pressure"]["checked"] is True
    found = [e for e in rep["effects"] if e["supported"]]
    assert [e["name"] for e in found] == ["transport_delay"]
    assert abs(found[0]["parameters"]["delay_s"] - 0.25) < 0.0125
    assert "not checked: position" in capsys.readouterr().out


@pytest.mark.parametrize("suffix", [".blf", ".asc"])
def test_bus_log_is_decoded_and_unknown_ids_are_counted(tmp_path, record, suffix):
    db = cantools.database.load_file(default_dbc_path())
    actuator = db.get_message_by_name("ActuatorState")
    sensors = db.get_message_by_name("EngineSensors")
    n = 400
    path = tmp_path / f"log{suffix}"
    with can.Logger(str(path)) as log:
        for i in range(n):
            ts = 1000.0 + record["t"][i]
            data = actuator.encode({"p_wg": record["p_wg"][i], "wg_pos": float(np.clip(record["wg_pos"][i], 0, 100)),
                                    "p_ac": record["p_ac"][i], "p_bc": record["p_bc"][i]})
            log(can.Message(timestamp=ts, arbitration_id=actuator.frame_id, data=data, is_extended_id=False))
            log(can.Message(timestamp=ts + 1e-4, arbitration_id=0x7AB, data=b"\x01\x02", is_extended_id=False))
            if i % 2 == 0:
                enc = sensors.encode({"CRC": 0, "Counter": i % 16, "CmdEcho": 0, "p_ic": 150.0,
                                      "N": float(record["N"][i]), "throttle": 100.0, "p_amb": 100.0})
                log(can.Message(timestamp=ts + 2e-4, arbitration_id=sensors.frame_id, data=enc, is_extended_id=False))
    data = loading.load(path)
    assert data.frames["unknown_id"] == n and data.frames["unknown_ids"] == [0x7AB]
    assert len(data) == n
    np.testing.assert_allclose(data["p_wg"], record["p_wg"][:n], atol=0.006)
    assert "N" in data and "wg_dc" not in data
