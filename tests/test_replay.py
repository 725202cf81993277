"""``ecuboost replay``: logged inputs through the tick, and clear errors naming line and column."""

import math

import numpy as np
import pytest
import tomli_w

from ecuboost.calibration import write_calibration
from ecuboost.cli import main
from ecuboost.controller import FAULT_Y_NONFINITE, Controller
from ecuboost.errors import DataFormatError
from ecuboost.measured import read_measured
from ecuboost.replay import replay_file

from calibrations import CONTROLLER_CAL_PATH, controller_calibration

HEADER = "t,p_ref,p_ic,N"


def write_csv(path, rows, header=HEADER):
    """Write a CSV with ``header`` and the given rows of cells."""
    path.write_text(header + "\n" + "".join(",".join(str(c) for c in row) + "\n" for row in rows))
    return path


def log_rows(n=50, Ts=0.01):
    """Return rows of a reference step 130 -> 170 kPa at 3000 rpm with a slowly rising boost and a NaN."""
    rows = []
    for k in range(n):
        y = 130.0 + 0.5 * k
        rows.append([round(k * Ts, 10), 130.0 if k < 10 else 170.0, "nan" if k == 30 else y, 3000.0])
    return rows


def test_replay_writes_one_row_per_tick_with_all_terms(tmp_path):
    rows = log_rows()
    src = write_csv(tmp_path / "in.csv", rows)
    out = tmp_path / "out.csv"
    assert main(["replay", str(src), "--cal", str(CONTROLLER_CAL_PATH), "-o", str(out)]) == 0
    got = read_measured(out)
    assert len(got) == len(rows)
    for name in ("t", "p_ref", "p_ic", "N", "wg_dc", "u_ff", "P", "I", "D", "Kp", "sat", "fault"):
        assert name in got
    cal = controller_calibration()
    # Row 0 at zero error: the feedforward at 130 kPa, 3000 rpm, midway between the 2500 and 3500 rpm rows.
    row = cal.ff_p_ref.index(130.0)
    ff = (cal.ff_duty[1][row] + cal.ff_duty[2][row]) / 2
    assert got["wg_dc"][0] == pytest.approx(ff, rel=1e-9)
    # Row 30 carries the NaN measurement: fail-safe duty, fault bit, input repeated as NaN.
    assert got["wg_dc"][30] == cal.failsafe_duty
    assert int(got["fault"][30]) == FAULT_Y_NONFINITE
    assert math.isnan(got["p_ic"][30])
    # Every row is what the controller called tick by tick gives (to the 9 digits written).
    ctl = Controller(cal)
    expected = [ctl.step(float(r), float(y), float(N)) for _, r, y, N in rows]
    np.testing.assert_allclose(got["wg_dc"], expected, rtol=1e-8)


def test_replay_with_another_calibration_and_tick(tmp_path):
    cal = controller_calibration().updated({"Ts": 0.005, "pid": {"Kp": 0.0, "Kd": 0.0, "Ki": 2.0}})
    cal_path = write_calibration(cal, tmp_path / "fast.toml")
    rows = [[k * 0.005, 150.0, 140.0, 3000.0] for k in range(4)]
    out = tmp_path / "out.csv"
    assert main(["replay", str(write_csv(tmp_path / "in.csv", rows)), "--cal", str(cal_path), "-o", str(out)]) == 0
    # I after k+1 ticks: 2 %/(kPa s) * 0.005 s * 10 kPa * (k+1).
    np.testing.assert_allclose(read_measured(out)["I"], 0.1 * np.arange(1, 5), rtol=1e-9)


BAD = [
    ("t,p_ref,N", [[0.0, 150.0, 3000.0]], r"line 1: missing required columns \['p_ic'\]"),
    (HEADER, [[0.0, 150.0, 140.0, 3000.0], [0.01, 150.0, "high", 3000.0]], r"line 3, column 'p_ic'"),
    (HEADER, [[0.0, 150.0, 140.0, 3000.0], ["nan", 150.0, 140.0, 3000.0]], r"line 3, column 't'.*finite"),
    (HEADER, [[0.0, 150.0, 140.0, 3000.0], [0.01, 150.0, 140.0, 3000.0], [0.01, 150.0, 140.0, 3000.0]],
     r"line 4, column 't'.*does not increase"),
    (HEADER, [[0.0, 150.0, 140.0, 3000.0], [0.01, 150.0, 140.0, 3000.0], [0.025, 150.0, 140.0, 3000.0]],
     r"line 4, column 't': step 0.015 s.*Ts = 0.01 s"),
]


@pytest.mark.parametrize(("header", "rows", "message"), BAD)
def test_bad_csv_is_an_error_naming_line_and_column_with_exit_code_2(tmp_path, capsys, header, rows, message):
    src = write_csv(tmp_path / "in.csv", rows, header)
    out = tmp_path / "out.csv"
    with pytest.raises(DataFormatError, match=message):
        replay_file(controller_calibration(), src, out)
    assert main(["replay", str(src), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("ecuboost replay: error: ") and str(src) in err
    assert not out.exists()


def test_step_within_one_percent_of_ts_is_accepted(tmp_path):
    rows = [[0.0, 150.0, 150.0, 3000.0], [0.0100999, 150.0, 150.0, 3000.0], [0.0200, 150.0, 150.0, 3000.0]]
    out = tmp_path / "out.csv"
    src = write_csv(tmp_path / "in.csv", rows)
    assert main(["replay", str(src), "--cal", str(CONTROLLER_CAL_PATH), "-o", str(out)]) == 0


def test_bad_calibration_is_exit_code_2_naming_file_and_key(tmp_path, capsys):
    cal = tmp_path / "cal.toml"
    d = controller_calibration().to_dict()
    d["gain_schedule"]["e2"] = 1.0
    cal.write_bytes(tomli_w.dumps(d).encode())
    src = write_csv(tmp_path / "in.csv", log_rows(3))
    assert main(["replay", str(src), "--cal", str(cal), "-o", str(tmp_path / "o.csv")]) == 2
    assert f"{cal}: gain_schedule.e2: must be >" in capsys.readouterr().err
