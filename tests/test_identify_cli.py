"""``ecuboost identify`` on logged steps in the measured-data schema."""

import json

import numpy as np

from ecuboost.cli import main
from ecuboost.measured import write_measured
from test_identify_steps import synthetic_step


def _log(path, N=None, **kw):
    """Write a synthetic duty step as a measured-data CSV at ``path``."""
    t, u, y = synthetic_step(1.1, 0.55, 0.3, 0.1, 80, 10.0, noise=0.1, **kw)
    write_measured(path, {"t": t, "N": np.full(len(t), 3500.0) if N is None else N, "wg_dc": u, "p_ic": y,
                          "p_amb": np.full(len(t), 100.0)})
    return t


def test_identify_writes_json(tmp_path, capsys):
    _log(tmp_path / "step.csv")
    assert main(["identify", str(tmp_path / "step.csv"), "--json", str(tmp_path / "out.json")]) == 0
    result = json.loads((tmp_path / "out.json").read_text())
    assert result["accepted"] is True and result["reason"] == ""
    assert abs(result["K"] - 1.1) < 0.03 and abs(result["zeta"] - 0.55) < 0.03 and abs(result["T"] - 0.3) < 0.015
    assert abs(result["delay_s"] - 0.1) < 1 / 80
    lo, hi = result["T_ci"]
    assert lo < result["T"] < hi
    assert 0 < result["nrmse"] < 0.05
    assert "zeta" in capsys.readouterr().out


def test_identify_rejected_experiment_gives_reason(tmp_path, capsys):
    t = _log(tmp_path / "step.csv", N=None)
    _log(tmp_path / "ramp.csv", N=np.linspace(3000.0, 3600.0, len(t)))
    assert main(["identify", str(tmp_path / "ramp.csv"), "--json", str(tmp_path / "out.json")]) == 1
    result = json.loads((tmp_path / "out.json").read_text())
    assert result["accepted"] is False and result["K"] is None
    assert "engine speed not held" in result["reason"] and "ramp.csv" in result["reason"]
    assert "rejected" in capsys.readouterr().out


def test_identify_active_region_option(tmp_path):
    _log(tmp_path / "step.csv")
    assert main(["identify", str(tmp_path / "step.csv"), "--active-region", "45:90"]) == 1


def test_identify_bad_file_is_a_clear_error(tmp_path, capsys):
    (tmp_path / "bad.csv").write_text("t,wg_dc\n0,1\n")
    assert main(["identify", str(tmp_path / "bad.csv")]) == 2
    assert "p_ic" in capsys.readouterr().err


def test_window_selects_one_step_of_a_longer_log(tmp_path, capsys):
    t, u, y = synthetic_step(1.1, 0.55, 0.3, 0.1, 80, 10.0, noise=0.1, post=16.0)
    back = t >= 10.0  # a second step, back down, 8 s after the first
    u = np.where(back, 40.0, u)
    y = y - np.where(back, 11.0 * (1 - np.exp(-(t - 10.0) / 0.2)), 0.0)
    write_measured(tmp_path / "two.csv", {"t": t, "wg_dc": u, "p_ic": y})
    assert main(["identify", str(tmp_path / "two.csv")]) == 1
    assert "duty not held after the step" in capsys.readouterr().out
    out = tmp_path / "one.json"
    assert main(["identify", str(tmp_path / "two.csv"), "--window", "0:10", "--json", str(out)]) == 0
    result = json.loads(out.read_text())
    assert abs(result["K"] - 1.1) < 0.03 and abs(result["T"] - 0.3) < 0.015
    assert main(["identify", str(tmp_path / "two.csv"), "--window", "50:60"]) == 1
    assert "no rows" in capsys.readouterr().out
