"""Tests of the measured-data CSV schema reader and writer."""

import numpy as np
import pytest

from ecuboost.errors import DataFormatError
from ecuboost.measured import SCHEMA_UNITS, read_measured, write_measured


def write_text(tmp_path, text, name="data.csv"):
    """Write ``text`` to a file in tmp_path and return its path."""
    path = tmp_path / name
    path.write_text(text)
    return path


def test_round_trip_keeps_values_and_orders_schema_columns_first(tmp_path):
    t = np.arange(5) * 0.0125
    columns = {"extra": np.arange(5.0), "p_ic": 100.0 + t, "t": t, "N": np.full(5, 2500.0)}
    path = tmp_path / "out.csv"
    write_measured(path, columns)
    assert path.read_text().splitlines()[0] == "t,N,p_ic,extra"
    data = read_measured(path, required=("t", "N", "p_ic"))
    for name, values in columns.items():
        np.testing.assert_allclose(data[name], values, rtol=1e-9)
    assert len(data) == 5 and "extra" in data and "wg_dc" not in data


def test_empty_and_nan_cells_read_as_nan_outside_t(tmp_path):
    path = write_text(tmp_path, "t,p_ic\n0,101\n0.1,\n0.2,nan\n")
    data = read_measured(path)
    assert data["p_ic"][0] == 101 and np.isnan(data["p_ic"][1:]).all()


@pytest.mark.parametrize(
    "text, fragments",
    [
        ("t,p_ic\n0,101\n0.1,abc\n", ["line 3", "'p_ic'", "'abc'"]),
        ("t,p_ic\n0,101\n0.1\n", ["line 3", "1 cells"]),
        ("t,p_ic\n0,101\nnan,102\n", ["line 3", "'t'", "finite"]),
        ("t,p_ic\n0,101\n0.2,102\n0.2,103\n", ["line 4", "'t'", "does not increase"]),
        ("t,p_ic\n0,101\n0.2,102\n0.1,103\n", ["line 4", "does not increase"]),
        ("t,p_ic,p_ic\n0,1,2\n", ["line 1", "duplicate", "p_ic"]),
        ("t,p_ic\n", ["no data rows"]),
        ("", ["empty file"]),
    ],
)
def test_bad_files_name_file_line_and_column(tmp_path, text, fragments):
    path = write_text(tmp_path, text)
    with pytest.raises(DataFormatError) as info:
        read_measured(path)
    message = str(info.value)
    assert str(path) in message
    for fragment in fragments:
        assert fragment in message


def test_missing_required_column_is_named(tmp_path):
    path = write_text(tmp_path, "t,p_ic\n0,101\n")
    with pytest.raises(DataFormatError, match=r"missing required columns \['N'\]"):
        read_measured(path, required=("t", "p_ic", "N"))


def test_missing_file_and_binary_file_are_clear_errors(tmp_path):
    with pytest.raises(DataFormatError, match="no such file"):
        read_measured(tmp_path / "absent.csv")
    binary = tmp_path / "log.csv"
    binary.write_bytes(b"\xff\xfe\x00\x81binary")
    with pytest.raises(DataFormatError, match="not a text CSV"):
        read_measured(binary)


def test_schema_names_units_for_every_column():
    assert SCHEMA_UNITS["p_ic"] == "kPa" and SCHEMA_UNITS["N"] == "rpm" and SCHEMA_UNITS["m_air"] == "kg/s"
    assert list(SCHEMA_UNITS)[0] == "t"
