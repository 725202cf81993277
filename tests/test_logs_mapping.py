"""Channel maps and time handling: bad maps, unknown channels and units, gauge, constants, duplicates, records."""

import numpy as np
import pytest

from ecuboost.cli import main
from ecuboost.errors import ChannelMapError, DataFormatError
from ecuboost.logs import read_log


def write(tmp_path, name, text):
    """Write ``text`` to ``name`` in tmp_path; return the path."""
    path = tmp_path / name
    path.write_text(text)
    return path


LAB = "zeit;drehzahl;ladedruck\ns;1/min;mbar\n0,00;2000;1200\n0,10;2100;1250\n0,20;2200;1300\n"
LAB_MAP = '[columns]\nt = "zeit"\nN = "drehzahl"\np_ic = "ladedruck"\n'


def test_a_map_with_units_from_the_file(tmp_path):
    data = read_log(write(tmp_path, "lab.txt", LAB), channels=write(tmp_path, "m.toml", LAB_MAP))
    np.testing.assert_allclose(data["p_ic"], [120.0, 125.0, 130.0])
    assert data.origin == {"t": "zeit [s]", "N": "drehzahl [rpm]", "p_ic": "ladedruck [mbar]"}


@pytest.mark.parametrize("text, fragment", [
    ('[columns]\nt = "zeit"\nN = "drezahl"\n', "columns.N: no channel 'drezahl' in"),
    ('[columns]\nt = "zeit"\np_ic = { channel = "ladedruck", unit = "furlong" }\n',
     "columns.p_ic.unit: unknown unit 'furlong'"),
    ('[columns]\nt = "zeit"\np_ic = { channel = "ladedruck", unit = "rpm" }\n',
     "unit 'rpm' (speed) cannot be converted to 'kPa' (pressure)"),
    ('[columns]\nt = "zeit"\np_ic = { channel = "ladedruck", gain = 2 }\n', "columns.p_ic: unknown key 'gain'"),
    ('[columns]\nt = "zeit"\nN = { channel = "drehzahl", gauge = true }\n', "only pressure columns (kPa) can be gauge"),
    ('[columns]\nt = "zeit"\np_ic = { channel = "ladedruck", gauge = true }\n', "there is no p_amb"),
    ('[columns]\nt = "zeit"\nN = "drehzahl"\n[constants]\nN = 2500.0\n', "'N' is both in [columns] and in [constants]"),
    ('[columns]\nt = "zeit"\n[constants]\nN = "fast"\n', "constants.N: 'fast' is not a number"),
    ('[colums]\nt = "zeit"\n', "unknown table [colums]"),
    ('[columns\nt = "zeit"\n', "not valid TOML"),
])
def test_bad_maps_exit_2_with_one_line_naming_the_key(tmp_path, capsys, text, fragment):
    log = write(tmp_path, "lab.txt", LAB)
    cmap = write(tmp_path, "bad.toml", text)
    assert main(["import", str(log), "--channels", str(cmap), "-o", str(tmp_path / "out.csv")]) == 2
    err = capsys.readouterr().err
    assert fragment in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out.csv").exists()


def test_an_unknown_channel_lists_the_nearest_names(tmp_path):
    with pytest.raises(ChannelMapError, match=r"nearest: 'drehzahl'"):
        read_log(write(tmp_path, "lab.txt", LAB), channels=write(tmp_path, "m.toml", '[columns]\nt = "zeit"\nN = "Drehzahl1"\n'))


def test_an_unknown_unit_in_the_file_names_channel_and_unit(tmp_path):
    log = write(tmp_path, "lab.txt", "zeit;afr\ns;lambda\n0;1,0\n0,1;0,9\n")
    with pytest.raises(DataFormatError, match=r"channel 'afr' \(column p_ic\): unknown unit 'lambda'"):
        read_log(log, channels=write(tmp_path, "m.toml", '[columns]\nt = "zeit"\np_ic = "afr"\n'))


def test_scale_offset_then_unit_and_constants(tmp_path):
    log = write(tmp_path, "raw.csv", "time,wgdc_raw,boost_raw\n0,80,50\n0.1,100,60\n")
    cmap = write(tmp_path, "m.toml", '[columns]\nt = "time"\nwg_dc = { channel = "wgdc_raw", scale = 0.5 }\n'
                 'p_ic = { channel = "boost_raw", scale = 0.02, offset = 0.1, unit = "bar" }\n'
                 '[constants]\nN = 2500.0\nT_amb = { value = 20.0, unit = "degC" }\n')
    data = read_log(log, channels=cmap)
    np.testing.assert_allclose(data["wg_dc"], [40.0, 50.0])
    np.testing.assert_allclose(data["p_ic"], [110.0, 130.0])  # (50 * 0.02 + 0.1) bar
    np.testing.assert_allclose(data["N"], [2500.0, 2500.0])
    np.testing.assert_allclose(data["T_amb"], [293.15, 293.15])


def test_jittered_time_is_kept_and_repeated_stamps_are_merged_naming_lines(tmp_path):
    log = write(tmp_path, "jitter.csv", "time,rpm\n0.000,1\n0.048,2\n0.103,3\n0.103,4\n0.151,5\n")
    data = read_log(log, channels=write(tmp_path, "m.toml", '[columns]\nt = "time"\nN = "rpm"\n'))
    np.testing.assert_array_equal(data["t"], [0.0, 0.048, 0.103, 0.151])
    np.testing.assert_array_equal(data["N"], [1.0, 2.0, 3.5, 5.0])
    assert any("1 rows repeat the time stamp of the row before; merged" in w and "line 5" in w for w in data.warnings)


@pytest.mark.parametrize("rows, fragment", [
    ("0.0,1\n0.1,2\n0.05,3\n", "line 4: time goes back from 0.1 s to 0.05 s"),
    ("0.0,1\n,2\n", "line 3: time stamp is nan"),
])
def test_bad_time_is_an_error_naming_the_line(tmp_path, rows, fragment):
    log = write(tmp_path, "bad_time.csv", "time,rpm\n" + rows)
    with pytest.raises(DataFormatError, match=f"bad_time.csv: {fragment}"):
        read_log(log, channels=write(tmp_path, "m.toml", '[columns]\nt = "time"\nN = "rpm"\n'))


def test_pauses_over_one_second_split_records_and_record_k_selects_one(tmp_path, capsys):
    t = np.r_[np.arange(0, 2, 0.1), 10 + np.arange(0, 3, 0.1), 20.5 + np.arange(0, 1, 0.1)]
    rows = "".join(f"{ti:.3f},{2000 + i}\n" for i, ti in enumerate(t))
    log = write(tmp_path, "pulls.csv", "time,rpm\n" + rows)
    cmap = write(tmp_path, "m.toml", '[columns]\nt = "time"\nN = "rpm"\n')
    whole = read_log(log, channels=cmap)
    assert whole.records == ((0, 20), (20, 50), (50, 60))
    second = read_log(log, channels=cmap, record=2)
    np.testing.assert_allclose(second["t"], t[20:50])
    assert second.source.endswith("record 2")
    out = tmp_path / "r2.csv"
    assert main(["import", str(log), "--channels", str(cmap), "--record", "2", "-o", str(out)]) == 0
    assert len(out.read_text().splitlines()) == 31
    assert main(["import", str(log), "--channels", str(cmap), "--record", "4", "-o", str(out)]) == 2
    assert "the log has 3 record(s)" in capsys.readouterr().err
    assert main(["channels", str(log), "--channels", str(cmap)]) == 0
    listing = capsys.readouterr().out
    assert "2: rows 21-50, t 10 .. 12.9 s" in listing and "3: rows 51-60" in listing


def test_a_required_column_the_map_does_not_give_is_named(tmp_path, capsys):
    log = write(tmp_path, "lab.txt", LAB)
    cmap = write(tmp_path, "m.toml", LAB_MAP)
    assert main(["identify", str(log), "--channels", str(cmap)]) == 2
    assert "missing required columns ['wg_dc']" in capsys.readouterr().err
