"""Text logs: MHD/bootmod3 CSV, generic delimited text (RomRaider style, decimal comma, units row), .msl."""

import numpy as np
import pytest

from ecuboost.errors import ChannelMapError, DataFormatError
from ecuboost.logs import read_log, read_raw

MHD_HEADER = ("Time,RPM (RPM),Boost (Bar),Boost target (Bar),Amb pressure (Bar),IAT (*C),WGDC After PID (%),"
              "WGDC Base Value (%),Throttle Position,Accel Ped. Pos. (%),log_2024-05-01_1200.csv")
MHD_PREAMBLE = "#Encoding: UTF-8\n#Ecu PRGID: 10051D0ABC\n#VIN: WBA0000000X000000\n#Logger: MHD\n"


def mhd_text(rows):
    """An MHD-style CSV: preamble, the header of the real logger, ``rows`` of 10 values and the file-name column."""
    body = "".join(",".join(rows_i) + ",\n" for rows_i in rows)
    return MHD_PREAMBLE + MHD_HEADER + "\n" + body


MHD_ROWS = [
    ["0.000", "2500", "-0", "0", "1.013", "25", "40.5", "38", "80", "90"],
    ["0.104", "2610", "0.35", "1.20", "1.013", "25", "41.0", "38", "82", "90"],
    ["0.197", "2750", "0.80", "1.20", "1.012", "26", "45.0", "39", "85", "95"],
    ["0.305", "2890", "1.05", "1.25", "1.012", "27", "52.5", "40", "99", "100"],
]


def test_mhd_log_reads_with_the_builtin_map(tmp_path):
    path = tmp_path / "pull.csv"
    path.write_text(mhd_text(MHD_ROWS))
    data = read_log(path)
    np.testing.assert_allclose(data["t"], [0.0, 0.104, 0.197, 0.305])
    np.testing.assert_allclose(data["N"], [2500, 2610, 2750, 2890])
    # gauge bar + ambient: 0.35 bar g at 1.013 bar = 136.3 kPa absolute
    np.testing.assert_allclose(data["p_ic"], [101.3, 136.3, 181.2, 206.2])
    np.testing.assert_allclose(data["p_amb"], [101.3, 101.3, 101.2, 101.2])
    assert np.isnan(data["p_ref"][0])  # target 0 = no target, not vacuum
    np.testing.assert_allclose(data["p_ref"][1:], [221.3, 221.2, 226.2])
    np.testing.assert_allclose(data["T_amb"], [298.15, 298.15, 299.15, 300.15])
    np.testing.assert_allclose(data["wg_dc"], [40.5, 41.0, 45.0, 52.5])
    np.testing.assert_allclose(data["u_ff"], [38, 38, 39, 40])
    np.testing.assert_allclose(data["throttle"], [80, 82, 85, 99])
    assert data.origin["p_ic"] == "Boost (Bar) [bar]"
    assert data.info["Ecu PRGID"] == "10051D0ABC" and data.info["VIN"] == "WBA0000000X000000"


def test_mhd_without_ambient_pressure_says_gauge_needs_p_amb(tmp_path):
    header = MHD_HEADER.replace("Amb pressure (Bar),", "")
    rows = "".join(",".join(r[:4] + r[5:]) + "\n" for r in MHD_ROWS)
    path = tmp_path / "no_amb.csv"
    path.write_text(MHD_PREAMBLE + header + "\n" + rows)
    with pytest.raises(ChannelMapError, match=r"columns.p_ic is gauge = true, but there is no p_amb"):
        read_log(path)


def test_romraider_style_semicolon_decimal_comma_units_in_names(tmp_path):
    path = tmp_path / "romraider.csv"
    path.write_text("Time (msec);Engine Speed (rpm);Manifold Absolute Pressure (psi);Intake Air Temperature (F)\n"
                    "0;2500;14,7;77\n50;2550;15,2;77,9\n100;2600;16,0;78,8\n", encoding="cp1252")
    raw = read_raw(path)
    assert raw.kind == "delimited"
    assert [c.unit for c in raw.channels.values()] == ["msec", "rpm", "psi", "F"]
    cmap = tmp_path / "romraider.toml"
    cmap.write_text('[columns]\nt = "Time"\nN = "Engine Speed"\np_ic = "Manifold Absolute Pressure"\n'
                    'T_amb = "Intake Air Temperature (F)"\n')
    data = read_log(path, channels=cmap)
    np.testing.assert_allclose(data["t"], [0.0, 0.05, 0.1])
    np.testing.assert_allclose(data["p_ic"], np.array([14.7, 15.2, 16.0]) * 6.894757293168361)
    np.testing.assert_allclose(data["T_amb"], [298.15, 298.65, 299.15])


@pytest.mark.parametrize("separator", ["\t", ";", ","])
def test_units_row_below_the_names(tmp_path, separator):
    decimal = "," if separator != "," else "."
    rows = [["time", "rpm", "map"], ["s", "rpm", "kPa"], ["0.0", "3000", "150.5"], ["0.1", "3100", "155.25"]]
    text = "\n".join(separator.join(cell.replace(".", decimal) for cell in row) for row in rows) + "\n"
    path = tmp_path / "units_row.txt"
    path.write_text(text)
    raw = read_raw(path)
    assert {n: c.unit for n, c in raw.channels.items()} == {"time": "s", "rpm": "rpm", "map": "kPa"}
    cmap = tmp_path / "m.toml"
    cmap.write_text('[columns]\nt = "time"\nN = "rpm"\np_ic = "map"\n')
    data = read_log(path, channels=cmap)
    np.testing.assert_allclose(data["p_ic"], [150.5, 155.25])


def test_megalogviewer_text_log_with_title_lines_units_row_and_a_marker(tmp_path):
    names = ["Time", "RPM", "MAP", "Baro", "MAT", "TPS", "Boost Duty"]
    unit_row = ["s", "RPM", "kPa", "kPa", "°F", "%", "%"]
    data_rows = [["0.000", "3000", "120.0", "100.0", "86.0", "60.0", "30.0"],
                 ["0.050", "3050", "125.0", "100.0", "86.0", "62.0", "31.0"],
                 ["0.100", "3100", "131.0", "100.0", "87.8", "64.0", "33.0"]]
    lines = ['"MS3 Format 0566.06P"', '"Capture Date: Mon Apr 01 10:00:00 2024"',
             "\t".join(names), "\t".join(unit_row), "\t".join(data_rows[0]), "\t".join(data_rows[1]),
             "MARK 000 - Manual - 10:00:00", "\t".join(data_rows[2])]
    path = tmp_path / "ms3.msl"
    path.write_text("\n".join(lines) + "\n", encoding="cp1252")
    raw = read_raw(path)
    assert raw.kind == "msl" and raw.markers == [(2, "MARK 000 - Manual - 10:00:00")]
    data = read_log(path)
    assert data.origin["p_ic"] == "MAP [kPa]"
    np.testing.assert_allclose(data["p_ic"], [120.0, 125.0, 131.0])
    np.testing.assert_allclose(data["T_amb"], [303.15, 303.15, 304.15])
    np.testing.assert_allclose(data["wg_dc"], [30.0, 31.0, 33.0])


@pytest.mark.parametrize("text, fragment", [
    ("Time,RPM (RPM)\n0,2500\n0.1,abc\n", "line 3, column 'RPM (RPM)': 'abc' is not a number"),
    ("Time,RPM (RPM)\n0,2500\n0.1,2500,7,8\n", "line 3: 4 cells, the names row has 2"),
    ("\n\n", "empty file"),
    ("#only\n#comments\n", "no table found"),
])
def test_bad_text_names_the_line_and_column(tmp_path, text, fragment):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(DataFormatError) as info:
        read_raw(path)
    assert fragment in str(info.value) and str(path) in str(info.value)


def test_bootmod3_style_names_in_another_case_and_psi_find_the_builtin_map(tmp_path):
    path = tmp_path / "bm3.csv"
    path.write_text("Time,RPM,Boost (psi),Boost Target (psi),Amb Pressure (psi),IAT (F),WGDC (%)\n"
                    "0.0,3000,10.0,12.0,14.5,86,55\n0.1,3100,11.0,12.0,14.5,86,60\n")
    data = read_log(path)
    np.testing.assert_allclose(data["p_ic"], np.array([24.5, 25.5]) * 6.894757293168361)
    np.testing.assert_allclose(data["p_ref"], 26.5 * 6.894757293168361)
    np.testing.assert_allclose(data["T_amb"], 303.15)
    np.testing.assert_allclose(data["wg_dc"], [55, 60])
