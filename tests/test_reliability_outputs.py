"""Whole or absent: a command that fails or is interrupted while writing its outputs leaves none of them
(an output it replaced comes back as it was); degenerate runs are refused before they start."""

import errno
import signal

import pytest

from ecuboost import atomicfile
from ecuboost.errors import Interrupted
from faults import SCENARIOS, files_under, one_line_error, run_main


def _fail_on_placement(monkeypatch, number, error):
    """Make the ``number``-th file a command places raise ``error`` instead (a signal or a full disk then)."""
    placed = []
    real = atomicfile._OutputSet.place

    def place(self, temporary, path):
        placed.append(path)
        if len(placed) == number:
            raise error
        real(self, temporary, path)

    monkeypatch.setattr(atomicfile._OutputSet, "place", place)
    return placed


@pytest.mark.parametrize("error, code", [
    (Interrupted(signal.SIGTERM), 143), (Interrupted(signal.SIGINT), 130),
    (OSError(errno.ENOSPC, "No space left on device"), 2),
], ids=["SIGTERM", "SIGINT", "full disk"])
def test_a_command_stopped_between_two_outputs_leaves_neither(tmp_path, capsys, monkeypatch, error, code):
    out, plot = tmp_path / "out.csv", tmp_path / "plots" / "out.png"
    placed = _fail_on_placement(monkeypatch, 2, error)
    result, _, err = run_main(capsys, ["sim", "--scenario", SCENARIOS / "duty_steps.toml", "-o", out, "--plot", plot])
    assert result == code, err
    assert len(placed) == 2  # the first output was in place when the second failed
    assert files_under(tmp_path) == set() and not (tmp_path / "plots").exists()


def test_an_output_replaced_before_the_failure_comes_back_as_it_was(tmp_path, capsys, monkeypatch):
    out = tmp_path / "out.csv"
    out.write_text("the previous run\n")
    _fail_on_placement(monkeypatch, 2, OSError(errno.ENOSPC, "No space left on device"))
    result, _, err = run_main(capsys, ["sim", "--scenario", SCENARIOS / "duty_steps.toml", "-o", out,
                                       "--plot", tmp_path / "out.png"])
    assert result == 2, err
    assert out.read_text() == "the previous run\n"
    assert files_under(tmp_path) == {out}


def test_a_command_that_succeeds_keeps_every_output_and_no_backup(tmp_path, capsys):
    out = tmp_path / "out.csv"
    out.write_text("the previous run\n")
    result, _, err = run_main(capsys, ["sim", "--scenario", SCENARIOS / "duty_steps.toml", "-o", out,
                                       "--plot", tmp_path / "out.png"])
    assert result == 0, err
    assert files_under(tmp_path) == {out, tmp_path / "out.png"} and out.read_text() != "the previous run\n"


def test_a_bench_whose_tick_is_below_its_resolution_is_refused_before_it_starts(tmp_path, capsys):
    cal = tmp_path / "cal.toml"
    shipped = (SCENARIOS.parent / "default_cal.toml").read_text()
    cal.write_text(shipped.replace("Ts = 0.01", "Ts = 1e-7", 1))
    assert "Ts = 1e-7" in cal.read_text()
    result, _, err = run_main(capsys, ["bench", "--scenario", SCENARIOS / "bench_short.toml", "--cal", cal,
                                       "-o", tmp_path / "run"])
    assert result == 2
    assert "Ts = 1e-07 s is below the bench's tick resolution" in one_line_error("bench", err)
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("argv, words", [
    (["tune", "--lambda", "-1", "-o", "{tmp}/cal.toml"], ["argument --lambda", "'-1'", "positive"]),
    (["tune", "--speeds", "5000:2000:500", "-o", "{tmp}/cal.toml"], ["argument --speeds", "positive speeds"]),
    (["identify", "x.csv", "--window", "3"], ["argument --window", "LO:HI"]),
    (["ecu", "--xcp-master-id", "0x900"], ["argument --xcp-master-id", "11-bit CAN ID"]),
], ids=["lambda -1", "speeds backwards", "window one number", "xcp id too large"])
def test_bad_option_values_are_refused_in_the_users_words_before_any_work(tmp_path, capsys, argv, words):
    with pytest.raises(SystemExit) as stop:
        run_main(capsys, [a.format(tmp=tmp_path) for a in argv])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    line = err.strip().splitlines()[-1]
    assert all(w in line for w in words) and "_pair" not in err and "lambda>" not in err, err
    assert files_under(tmp_path) == set()


@pytest.mark.slow
@pytest.mark.parametrize("number", [1, 3])
def test_analyze_stopped_in_its_output_phase_leaves_no_json_and_no_report(tmp_path, capsys, monkeypatch, number):
    data = tmp_path / "in" / "run.csv"
    assert run_main(capsys, ["sim", "--scenario", SCENARIOS / "duty_steps.toml", "-o", data])[0] == 0
    placed = _fail_on_placement(monkeypatch, number, Interrupted(signal.SIGTERM))
    code, _, err = run_main(capsys, ["analyze", data, "--json", tmp_path / "out" / "report.json",
                                     "--report", tmp_path / "out" / "report"])
    assert code == 143, err
    assert len(placed) == number
    assert files_under(tmp_path) == {data} and not (tmp_path / "out").exists()
