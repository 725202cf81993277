"""Real SIGINT / SIGTERM sent to running commands: a clean end, every sent frame logged, partial metrics, exit 130 / 143."""

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from ecuboost.can.log import read_log

from faults import SCENARIOS, files_under, run_process


def _start(argv, cwd=None) -> subprocess.Popen:
    """Start ``python -m ecuboost argv``."""
    return subprocess.Popen([sys.executable, "-m", "ecuboost", *map(str, argv)], cwd=cwd,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for(condition, process, timeout_s=120.0) -> None:
    """Poll ``condition()`` until true; fail if ``process`` ends first or time runs out."""
    end = time.monotonic() + timeout_s
    while not condition():
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < end, "timed out"
        time.sleep(0.05)


def _long_scenario(tmp_path, duration_s=600.0) -> Path:
    """Return the demo scenario stretched to duration_s (s), so a signal always lands while it runs."""
    text = (SCENARIOS / "demo.toml").read_text().replace("duration = 12.0", f"duration = {duration_s}")
    path = tmp_path / "long.toml"
    path.write_text(text)
    return path


def _growing_log(run) -> bool:
    """Tell whether the bench's log, still under its temporary name, holds some frames (ASC, 40 kB)."""
    return any(p.stat().st_size > 40_000 for p in Path(run).glob(".bus.*.asc")) if Path(run).is_dir() else False


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
@pytest.mark.parametrize("command", ["bench", "demo"])
def test_bench_or_demo_on_a_signal_logs_every_sent_frame_and_writes_partial_metrics(command, signum, tmp_path):
    run = tmp_path / "RUN"
    run.mkdir()
    (run / "metrics.json").write_text('{"from": "an earlier run"}\n')
    (run / "bus.blf").write_bytes(b"an earlier run's log")
    process = _start([command, "--scenario", _long_scenario(tmp_path), "--log-format", "asc", "-o", run])
    _wait_for(lambda: _growing_log(run), process)
    process.send_signal(signum)
    out, err = process.communicate(timeout=120)
    name = signal.Signals(signum).name
    assert process.returncode == 128 + signum, err
    assert err.strip().splitlines() == [err.strip()] and err.startswith(f"ecuboost {command}: interrupted by {name}: "
                                                                         "partial run ("), err
    metrics = json.loads((run / "metrics.json").read_text())
    assert metrics["partial"] is True and 0.0 < metrics["ran_s"] < 600.0
    frames = read_log(run / "bus.asc")  # complete: closed with its End TriggerBlock
    assert metrics["frames_sent"] == metrics["frames_logged"] == len(frames) > 500
    assert sorted(p.name for p in files_under(run)) == sorted(
        ["bus.asc", "run.csv", "run.png", "metrics.json", "ecu_stats.json", "plant_stats.json", "driver_stats.json"])
    print(f"{command} {name}: frames sent {metrics['frames_sent']}, logged {len(frames)}, ran {metrics['ran_s']:g} s")


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
@pytest.mark.parametrize("peer", ["plant", "ecu"])
def test_a_peer_on_a_signal_closes_its_log_with_every_sent_frame_and_marks_its_stats_partial(peer, signum, tmp_path):
    log, stats = tmp_path / f"{peer}.asc", tmp_path / f"{peer}.json"
    channel = f"faults-{peer}-{signal.Signals(signum).name}"
    process = _start([peer, "--interface", "virtual", "--channel", channel, "--log", log, "--stats", stats,
                      "--duration", "600"])
    _wait_for(lambda: any(p.stat().st_size > 20_000 for p in tmp_path.glob(f".{peer}.*.asc")), process)
    process.send_signal(signum)
    out, err = process.communicate(timeout=120)
    name = signal.Signals(signum).name
    assert process.returncode == 128 + signum, err
    assert err.strip().splitlines()[-1] == f"ecuboost {peer}: interrupted by {name}: {peer} stopped; log written, " \
                                           "stats written", err
    counters = json.loads(stats.read_text())
    assert counters["partial"] is True and 0.0 < counters["ran_s"] < 600.0
    assert len(read_log(log)) == counters["link_sent"] > 100  # alone on its bus: the log holds what it sent
    assert sorted(p.name for p in files_under(tmp_path)) == sorted([log.name, stats.name])
    print(f"{peer} {name}: frames sent {counters['link_sent']}, logged {len(read_log(log))}")


def _children(pid) -> set:
    """Return the ids of the live child processes of ``pid`` (Linux /proc)."""
    kids = set()
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            kids.add(int(stat.parent.name))
    return kids


class _Lines:
    """The lines a process writes to stderr, collected by a thread as they come (for readiness signals)."""

    def __init__(self, process):
        """Start reading ``process.stderr``."""
        self.lines = []
        self.thread = threading.Thread(target=lambda: self.lines.extend(iter(process.stderr.readline, "")),
                                       daemon=True)
        self.thread.start()

    def seen(self, text) -> bool:
        """Tell whether a line containing ``text`` has come."""
        return any(text in line for line in list(self.lines))

    def rest(self) -> list:
        """Every line, once the process has closed stderr."""
        self.thread.join(timeout=120)
        return [line.rstrip("\n") for line in self.lines]


def test_tune_on_sigterm_takes_its_sweep_workers_with_it(tmp_path):
    process = _start(["tune", "--speeds", "3000,4000", "--exhaustive", "--workers", "2", "-o", tmp_path / "cal.toml"])
    lines = _Lines(process)
    _wait_for(lambda: lines.seen("lambda study:") and len(_children(process.pid)) >= 2, process, timeout_s=600)
    workers = _children(process.pid)  # the sweep's workers, computing the lambda study now
    process.send_signal(signal.SIGTERM)
    process.wait(timeout=120)
    assert process.returncode == 143, lines.rest()
    assert lines.rest()[-1] == "ecuboost tune: interrupted by SIGTERM"
    assert not [pid for pid in workers if Path(f"/proc/{pid}").exists()
                and Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"]  # gone with it
    assert files_under(tmp_path) == set()  # no calibration, no report: the tune did not finish


def test_analyze_on_sigint_writes_nothing(tmp_path):
    data = tmp_path / "run.csv"
    sim = run_process(["sim", "--scenario", _long_scenario(tmp_path, 3600.0), "-o", data])  # analysed in > 3 s
    assert sim.returncode == 0, sim.stderr
    process = _start(["analyze", data, "--json", tmp_path / "report.json", "--report", tmp_path / "report"])
    time.sleep(3.0)
    process.send_signal(signal.SIGINT)
    out, err = process.communicate(timeout=120)
    assert process.returncode == 130, err
    assert err.strip().splitlines()[-1] == "ecuboost analyze: interrupted by SIGINT"
    assert sorted(p.name for p in files_under(tmp_path)) == ["long.toml", "run.csv"]


def test_a_signal_whose_exception_a_callback_dropped_still_ends_the_command_with_nothing_written(tmp_path, capsys,
                                                                                                  monkeypatch):
    """As a C callback (numba's cache) does: the handler's exception is raised inside it and dropped there."""
    from ecuboost.analysis import extend
    from ecuboost.cli import main

    data = tmp_path / "run.csv"
    assert main(["sim", "--scenario", str(SCENARIOS / "duty_steps.toml"), "-o", str(data)]) == 0
    analyse = extend.analyse

    def dropping(*args, **kwargs):
        try:
            os.kill(os.getpid(), signal.SIGINT)
        except BaseException:  # noqa: B036 - the callback drops whatever is raised in it
            pass
        return analyse(*args, **kwargs)

    monkeypatch.setattr(extend, "analyse", dropping)
    code = main(["analyze", str(data), "--json", str(tmp_path / "report.json"), "--report", str(tmp_path / "report")])
    assert code == 130
    assert capsys.readouterr().err.strip().splitlines()[-1] == "ecuboost analyze: interrupted by SIGINT"
    assert sorted(p.name for p in files_under(tmp_path)) == ["run.csv"]


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_bench_on_a_signal_during_its_evaluation_finishes_it_and_marks_the_run_partial(signum, tmp_path, capsys,
                                                                                      monkeypatch):
    """The signal is sent from inside the evaluation (as the plot is drawn), so it lands there every time."""
    from ecuboost.cli import main
    from ecuboost.hil import bench

    drawn = bench.plot_run

    def signalled_plot(*args, **kwargs):
        os.kill(os.getpid(), signum)
        return drawn(*args, **kwargs)

    monkeypatch.setattr(bench, "plot_run", signalled_plot)
    run = tmp_path / "RUN"
    code = main(["bench", "--scenario", "bench_short", "-o", str(run)])
    err = capsys.readouterr().err
    name = signal.Signals(signum).name
    assert code == 128 + signum, err
    assert err.strip() == (f"ecuboost bench: interrupted by {name}: partial run (4 of 4 s; the signal came during "
                           f"the evaluation) written to {run}/"), err
    metrics = json.loads((run / "metrics.json").read_text())
    assert metrics["partial"] is True and metrics["ran_s"] == 4.0
    assert metrics["frames_sent"] == metrics["frames_logged"] == len(read_log(run / "bus.blf"))
    assert sorted(p.name for p in files_under(run)) == sorted(
        ["bus.blf", "run.csv", "run.png", "metrics.json", "ecu_stats.json", "plant_stats.json", "driver_stats.json"])
