"""The channels and import commands, and --channels on analyze, identify and replay."""

import numpy as np

from ecuboost.cli import main
from ecuboost.measured import read_measured
from test_logs_text import MHD_ROWS, mhd_text


def test_channels_lists_units_rate_range_records_and_the_builtin_map(tmp_path, capsys):
    path = tmp_path / "pull.csv"
    path.write_text(mhd_text(MHD_ROWS))
    assert main(["channels", str(path)]) == 0
    out = capsys.readouterr().out
    assert "MHD/bootmod3 CSV, 11 channels" in out and "Ecu PRGID: 10051D0ABC" in out
    boost = next(line for line in out.splitlines() if line.startswith("Boost (Bar)"))
    assert boost.split()[2:] == ["Bar", "4", "9.61538", "-0", "1.05"]  # median step 0.104 s
    assert "1: rows 1-4, t 0 .. 0.305 s" in out and "channel map: built-in map mhd" in out
    assert 'p_ref = { channel = "Boost target (Bar)", gauge = true, missing = 0 }' in out


def test_channels_guesses_a_starter_map_for_an_unknown_log(tmp_path, capsys):
    path = tmp_path / "dyno.csv"
    path.write_text("Time,Engine Speed,MAP,IAT,Boost Duty,Lambda\ns,rpm,kPa,C,%,-\n0,3000,150,30,40,0.8\n"
                    "0.1,3010,152,30,41,0.81\n")
    assert main(["channels", str(path)]) == 0
    out = capsys.readouterr().out
    assert "no built-in channel map" in out
    starter = out[out.index("[columns]"):]
    assert 't = { channel = "Time", unit = "s" }' in starter
    assert 'N = { channel = "Engine Speed", unit = "rpm" }' in starter
    assert 'p_ic = { channel = "MAP", unit = "kPa" }' in starter
    assert 'T_amb = { channel = "IAT", unit = "degC" }' in starter
    assert 'wg_dc = { channel = "Boost Duty", unit = "%" }' in starter
    cmap = tmp_path / "starter.toml"
    cmap.write_text(starter)
    out_csv = tmp_path / "dyno_schema.csv"
    assert main(["import", str(path), "--channels", str(cmap), "-o", str(out_csv)]) == 0
    data = read_measured(out_csv)
    np.testing.assert_allclose(data["T_amb"], [303.15, 303.15])


def test_import_writes_the_schema_and_empty_cells_outside_a_channels_span(tmp_path, capsys):
    path = tmp_path / "pull.csv"
    path.write_text(mhd_text(MHD_ROWS))
    out = tmp_path / "pull_schema.csv"
    assert main(["import", str(path), "-o", str(out)]) == 0
    text = out.read_text().splitlines()
    assert text[0] == "t,N,wg_dc,p_ic,p_amb,T_amb,throttle,p_ref,u_ff"
    assert text[1].split(",")[7] == ""  # no target at part load: an empty cell
    printed = capsys.readouterr().out
    assert "wrote 4 rows" in printed and "p_ic      <- Boost (Bar) [bar]" in printed
