"""Pressures read without a stated unit: bar or Pa taken as kPa is refused by every reader, a stated unit converts."""

import json

import numpy as np
import pytest

from ecuboost.errors import DataFormatError
from ecuboost.logs import read_log
from ecuboost.logs.magnitude import likely_units

from faults import one_line_error, run_main, step_csv

SCALE = {"kPa": 1.0, "bar": 0.01, "Pa": 1000.0}
"""Value in the unit per kPa."""


def _in_unit(path, unit, name="p_ic"):
    """Rewrite the kPa step CSV ``path`` (columns t,wg_dc,p_ic,N plus p_ref) with column ``name`` in ``unit``; return it."""
    lines = path.read_text().splitlines()
    header = lines[0].split(",") + ["p_ref"]
    j = header.index(name)
    out = [",".join(header)]
    for row in lines[1:]:
        cells = row.split(",") + ["150"]
        cells[j] = f"{float(cells[j]) * SCALE[unit]:.9g}"
        out.append(",".join(cells))
    path.write_text("\n".join(out) + "\n")
    return path


@pytest.mark.parametrize("unit, low, high", [("bar", 1.3, 1.5), ("Pa", 130000.0, 150000.0)])
@pytest.mark.parametrize("command", ["identify", "analyze", "replay", "import"])
def test_bar_or_pa_without_a_unit_is_refused_by_every_reader(command, unit, low, high, tmp_path, capsys):
    path = _in_unit(step_csv(tmp_path / f"p_ic_in_{unit}.csv"), unit)
    out = tmp_path / "out"
    argv = {"identify": ["identify", path, "--json", out],
            "analyze": ["analyze", path, "--json", out],
            "replay": ["replay", path, "-o", out],
            "import": ["import", path, "-o", out]}[command]
    code, _, err = run_main(capsys, argv)
    assert code == 2, err
    line = one_line_error(command, err)
    assert str(path) in line and "column p_ic" in line and f'unit = "{unit}"' in line, line
    observed = line.split(" span ")[1].split(",")[0]
    first, last = (float(v) for v in observed.split(" … "))
    assert low * 0.999 <= first <= last <= high * 1.001, line  # the observed range, in the file's numbers
    assert not out.exists()


def test_kpa_without_a_unit_is_read_as_kpa(tmp_path):
    data = read_log(step_csv(tmp_path / "kpa.csv"), required=("t", "p_ic"))
    assert 130.0 <= np.nanmin(data["p_ic"]) and np.nanmax(data["p_ic"]) <= 150.0


@pytest.mark.parametrize("unit", ["bar", "Pa"])
def test_a_stated_unit_converts_and_identify_finds_the_same_plant(unit, tmp_path, capsys):
    kpa = step_csv(tmp_path / "kpa.csv")
    other = _in_unit(step_csv(tmp_path / f"{unit}.csv"), unit)
    cmap = tmp_path / "map.toml"
    cmap.write_text(f'[columns]\nt = "t"\nwg_dc = "wg_dc"\nN = "N"\np_ic = {{ channel = "p_ic", unit = "{unit}" }}\n')
    assert run_main(capsys, ["identify", kpa, "--json", tmp_path / "kpa.json"])[0] == 0
    code, _, err = run_main(capsys, ["identify", other, "--channels", cmap, "--json", tmp_path / "other.json"])
    assert code == 0, err
    first, second = (json.loads((tmp_path / f"{n}.json").read_text()) for n in ("kpa", "other"))
    assert second["K"] == pytest.approx(first["K"], rel=1e-6)
    assert second["K"] == pytest.approx(-1.0, rel=0.01)  # -20 kPa for +20 % duty, as step_csv writes


def test_a_unit_in_the_header_of_a_delimited_log_converts(tmp_path):
    path = tmp_path / "named.csv"
    rows = [f"{0.01 * k:.2f},{1.0 + 0.001 * k:.4f},{1.013:.3f}" for k in range(200)]
    path.write_text("Time [s],Boost [bar],Baro [bar]\n" + "\n".join(rows) + "\n")
    cmap = tmp_path / "map.toml"
    cmap.write_text('[columns]\nt = "Time"\np_ic = "Boost"\np_amb = "Baro"\n')
    data = read_log(path, channels=cmap)
    assert data["p_ic"][0] == pytest.approx(100.0) and data["p_amb"][0] == pytest.approx(101.3)


def test_psi_ambient_and_hpa_boost_are_named_and_a_delimited_log_without_units_is_checked_too(tmp_path):
    path = tmp_path / "plain.csv"
    path.write_text("Time,MAP,Baro\n" + "".join(f"{0.01 * k:.2f},{1400 + k},14.7\n" for k in range(200)))
    cmap = tmp_path / "map.toml"
    cmap.write_text('[columns]\nt = "Time"\np_im = "MAP"\n')
    with pytest.raises(DataFormatError, match=r"channel 'MAP' \(column p_im\).* as hPa .*unit = \"hPa\""):
        read_log(path, channels=cmap)
    cmap.write_text('[columns]\nt = "Time"\np_amb = "Baro"\n')
    with pytest.raises(DataFormatError, match=r"column p_amb.*14\.7 … 14\.7.* as psi"):
        read_log(path, channels=cmap)


def test_outliers_and_columns_that_fit_no_unit_do_not_decide():
    kpa = np.full(1000, 150.0)
    kpa[::200] = 1.5  # five samples that look like bar among 1000 in kPa
    assert likely_units(kpa)[2] == ()
    assert likely_units(np.zeros(100))[2] == ()  # an unlogged channel written as 0 fits no unit: not a unit mistake
    assert likely_units(np.full(10, np.nan))[2] == ()
    assert likely_units(np.linspace(0.3, 2.5, 50))[2] == ("bar",)
    assert likely_units(np.linspace(30e3, 250e3, 50))[2] == ("Pa",)
