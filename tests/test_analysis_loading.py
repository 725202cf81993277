"""Input robustness of the analysis: units, NaNs, gaps, bad time, wrong extensions, missing columns, bus logs."""

import json

import can
import numpy as np
import pytest

import synthetic

from ecuboost.analysis import loading
from ecuboost.hil.signals import bus_map
from ecuboost.cli import main
from ecuboost.errors import DataFormatError
from ecuboost.measured import write_measured


@pytest.fixture(scope="module")
def record():
    """A short synthetic record with a hidden transport delay."""
    cols, _ = synthetic.generate(11, effects={"transport_delay": {"delay_s": 0.25}}, duration_s=60.0, fs_hz=80.0)
    return cols


@pytest.mark.parametrize("factor, unit", [(0.01, "bar"), (1000.0, "Pa"), (1.0 / 6.894757293168361, "psi")])
def test_pressures_in_another_unit_are_converted_by_the_channel_map(tmp_path, record, factor, unit):
    path = tmp_path / "units.csv"
    write_measured(path, dict(record, p_wg=record["p_wg"] * factor))
    cmap = tmp_path / "map.toml"
    cmap.write_text("[columns]\n" + "".join(f'{n} = "{n}"\n' for n in record if n != "p_wg")
                    + f'p_wg = {{ channel = "p_wg", unit = "{unit}" }}\n')
    data = loading.load(path, channels=cmap)
    np.testing.assert_allclose(data["p_wg"], record["p_wg"], rtol=1e-6)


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


def test_content_decides_the_format_and_an_extension_that_disagrees_is_noted(tmp_path, record):
    csv_path = tmp_path / "data.csv"
    write_measured(csv_path, {k: v[:50] for k, v in record.items()})
    fake_blf = tmp_path / "data.blf"
    fake_blf.write_bytes(csv_path.read_bytes())
    data = loading.load(fake_blf)
    np.testing.assert_allclose(data["p_wg"], record["p_wg"][:50], rtol=1e-6)
    assert any("extension says .blf" in w for w in data.warnings)
    garbage = tmp_path / "garbage.csv"
    garbage.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(DataFormatError, match="garbage.csv: byte offset 0: binary content"):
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
    codec = bus_map().codec
    actuator, sensors = codec["ActuatorState"], codec["EngineSensors"]
    n = 400
    path = tmp_path / f"log{suffix}"
    with can.Logger(str(path)) as log:
        for i in range(n):
            ts = 1000.0 + record["t"][i]
            data = actuator.encode({"p_wg": record["p_wg"][i], "p_ac": record["p_ac"][i],
                                    "wg_pos": float(np.clip(record["wg_pos"][i], 0, 100)), "p_bc": record["p_bc"][i]})
            log(can.Message(timestamp=ts, arbitration_id=actuator.frame_id, data=data, is_extended_id=False))
            log(can.Message(timestamp=ts + 1e-4, arbitration_id=0x7AB, data=b"\x01\x02", is_extended_id=False))
            if i % 2 == 0:
                enc = sensors.encode_protected({"CmdEcho": 0, "p_ic": 150.0, "N": float(record["N"][i]),
                                                "throttle": 100.0, "p_amb": 100.0}, i // 2)
                log(can.Message(timestamp=ts + 2e-4, arbitration_id=sensors.frame_id, data=enc, is_extended_id=False))
    data = loading.load(path)
    assert data.frames["ignored"] == n and data.frames["logged"] == 2 * n + n // 2
    assert len(data) == n // 2  # one row per EngineSensors frame (the p_ic frames), newest values held
    np.testing.assert_allclose(data["p_wg"], record["p_wg"][:n:2], atol=0.006)
    assert "N" in data and "wg_dc" not in data
