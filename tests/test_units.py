"""The one unit table (ecuboost.units) against hand-worked conversions, log spellings, and its use through a channel map."""

import numpy as np
import pytest

from ecuboost import units
from ecuboost.logs import read_log

# (value, unit as a log spells it, schema unit, hand-worked result)
HAND_WORKED = [
    (1.0, "bar", "kPa", 100.0),
    (1.0, "Bar", "kPa", 100.0),
    (2.5, "psi", "kPa", 17.2368932329),          # 2.5 * 0.45359237 * 9.80665 / 0.0254**2 / 1000
    (101325.0, "Pa", "kPa", 101.325),
    (1013.25, "hPa", "kPa", 101.325),
    (1013.25, "mbar", "kPa", 101.325),
    (150.0, "kPa", "kPa", 150.0),
    (25.0, "degC", "K", 298.15),
    (25.0, "*C", "K", 298.15),
    (-40.0, "°C", "K", 233.15),
    (212.0, "degF", "K", 373.15),                 # (212 - 32) * 5/9 + 273.15
    (-40.0, "°F", "K", 233.15),
    (300.0, "K", "K", 300.0),
    (60000.0, "rpm", "rad/s", 6283.18530718),     # 60000 * 2 pi / 60
    (1000.0, "rad/s", "rpm", 9549.29658551),      # 1000 * 60 / (2 pi)
    (2500.0, "1/min", "rpm", 2500.0),
    (40.0, "%", "%", 40.0),
    (100.0, "g/s", "kg/s", 0.1),
    (1.0, "lb/min", "kg/s", 0.00755987283),       # 0.45359237 / 60
    (36.0, "kg/h", "kg/s", 0.01),
    (0.2, "kg/s", "kg/s", 0.2),
    (1500.0, "ms", "s", 1.5),
    (1500.0, "msec", "s", 1.5),
    (2.0, "s", "s", 2.0),
]


@pytest.mark.parametrize("value, spelling, target, expected", HAND_WORKED)
def test_conversion_matches_the_hand_worked_value(value, spelling, target, expected):
    assert units.convert(np.array([value]), units.canonical(spelling), target)[0] == pytest.approx(expected, rel=1e-9)


def test_required_units_are_all_known():
    for name in ("kPa", "Pa", "hPa", "mbar", "bar", "psi", "degC", "degF", "K", "rpm", "rad/s", "%", "g/s",
                 "kg/s", "lb/min", "s", "ms"):
        assert units.canonical(name) == name


def test_log_spellings_name_their_unit():
    spellings = {"Bar": "bar", "*C": "degC", "deg C": "degC", "°F": "degF", "F": "degF", "RPM": "rpm",
                 "1/min": "rpm", "PSI": "psi", "sec": "s", "msec": "ms", "lbs/min": "lb/min", "KPA": "kPa"}
    assert {s: units.canonical(s) for s in spellings} == spellings


def test_a_unit_of_another_quantity_is_refused_naming_both():
    with pytest.raises(units.UnitError, match=r"unit 'rpm' \(speed\) cannot be converted to 'kPa' \(pressure\)"):
        units.convert(np.ones(2), "rpm", "kPa")


def test_an_unknown_unit_is_refused_naming_it():
    with pytest.raises(units.UnitError, match="unknown unit 'lambda'"):
        units.canonical("lambda")


def test_map_units_convert_each_column_to_the_schema(tmp_path):
    log = tmp_path / "lab.csv"
    log.write_text("time_ms;boost_psi;temp_F;turbo_rpm;maf_lbmin\n0;14,5;77;60000;30\n100;15,0;86;90000;33\n")
    cmap = tmp_path / "map.toml"
    cmap.write_text('[columns]\nt = { channel = "time_ms", unit = "ms" }\n'
                    'p_ic = { channel = "boost_psi", unit = "psi", gauge = true }\n'
                    'T_amb = { channel = "temp_F", unit = "degF" }\n'
                    'w_tc = { channel = "turbo_rpm", unit = "rpm" }\n'
                    'm_air = { channel = "maf_lbmin", unit = "lb/min" }\n'
                    '[constants]\np_amb = { value = 1013.0, unit = "hPa" }\n')
    data = read_log(log, channels=cmap)
    np.testing.assert_allclose(data["t"], [0.0, 0.1])
    np.testing.assert_allclose(data["p_ic"], [14.5 * 6.894757293168361 + 101.3, 15.0 * 6.894757293168361 + 101.3])
    np.testing.assert_allclose(data["T_amb"], [298.15, 303.15])
    np.testing.assert_allclose(data["w_tc"], [2000 * np.pi, 3000 * np.pi])
    np.testing.assert_allclose(data["m_air"], [30 * 0.45359237 / 60, 33 * 0.45359237 / 60])
    np.testing.assert_allclose(data["p_amb"], [101.3, 101.3])
    assert data.origin["p_ic"] == "boost_psi [psi]" and data.origin["p_amb"] == "constant 101.3"
