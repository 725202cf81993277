"""Real-time runner: drift-free deadlines t0 + k·Ts, deadline misses, SIGTERM of an ECU process."""

import ctypes
import errno
import json
import os
import signal
import subprocess
import sys
import time

import can
import pytest

from ecuboost.hil.signals import bus_map
from ecuboost.hil.lockstep import new_virtual_channel
from ecuboost.hil.peer import Peer
from ecuboost.hil import rtsched
from ecuboost.hil.realtime import StopFlag, run_realtime
from ecuboost.hil.timing import TickStats
from ecuboost.calibration import load_calibration


class FakeClock:
    """Monotonic time that moves only when the peer waits on the bus or works."""

    def __init__(self):
        self.now = 1000.0

    def __call__(self):
        return self.now


class IdleLink:
    """A bus with no traffic: recv(timeout) lets ``timeout`` pass on the fake clock."""

    def __init__(self, clock):
        self.clock = clock

    def recv(self, timeout_s):
        self.clock.now += timeout_s
        return None

    def close(self):
        pass


class Ticker(Peer):
    """Records its tick times; each tick takes ``work_s``, tick number ``slow_at`` takes ``slow_s``."""

    def __init__(self, clock, period_s, work_s=0.0002, slow_at=None, slow_s=0.0):
        super().__init__(IdleLink(clock), None)
        self.clock, self.period_s, self.work_s, self.slow_at, self.slow_s = clock, period_s, work_s, slow_at, slow_s
        self.times, self.started = [], []
        self.stats = TickStats(period_s)

    def on_tick(self, t, late_s):
        self.times.append(t)
        self.started.append(self.clock())
        self.stats.record(late_s)
        self.clock.now += self.slow_s if len(self.times) == self.slow_at else self.work_s


def test_deadlines_are_on_the_grid_and_do_not_drift():
    clock = FakeClock()
    t0 = clock()
    peer = Ticker(clock, 0.005, work_s=0.004)  # 80 % of every period spent working
    run_realtime(peer, StopFlag(), duration_s=0.5, clock=clock)
    assert len(peer.times) == 101
    assert peer.times == [k * 0.005 for k in range(101)]
    # each tick starts at t0 + k·Ts, not after k·(Ts + work): no drift
    assert peer.started == pytest.approx([t0 + k * 0.005 for k in range(101)], abs=1e-9)
    assert peer.stats.deadline_misses == 0


def test_an_overrun_counts_misses_and_stays_on_the_grid():
    clock = FakeClock()
    t0 = clock()
    peer = Ticker(clock, 0.01, slow_at=10, slow_s=0.035)
    run_realtime(peer, StopFlag(), duration_s=0.3, clock=clock)
    # tick 10 at 0.09 s ran 35 ms, until 0.125 s: slots 0.10 and 0.11 are lost, the next tick is 0.12
    assert peer.stats.deadline_misses == 2
    k = [round(t / 0.01) for t in peer.times]
    assert k[:10] == list(range(10)) and k[10:] == list(range(12, 31))
    assert peer.started[11] == pytest.approx(t0 + 0.13, abs=1e-9)
    assert peer.stats.late_s[10] == pytest.approx(0.025)


class RefusingLibc:
    """A C library whose mlockall and prctl fail with EPERM, as for a process without the rights."""

    @staticmethod
    def _refuse(*_args):
        ctypes.set_errno(errno.EPERM)
        return -1

    mlockall = prctl = _refuse


def test_realtime_refused_falls_back_to_the_normal_scheduler_and_says_why(monkeypatch):
    def no_fifo(*_args):
        raise PermissionError(errno.EPERM, os.strerror(errno.EPERM))

    monkeypatch.setattr(rtsched.os, "sched_setscheduler", no_fifo)
    monkeypatch.setattr(rtsched, "_libc", RefusingLibc)
    clock = FakeClock()
    peer = Ticker(clock, 0.01)
    run_realtime(peer, StopFlag(), duration_s=0.1, clock=clock, realtime=True)
    granted = peer.input.summary()
    assert len(peer.times) == 11 and peer.stats.deadline_misses == 0
    assert granted["rt_scheduler"] == "SCHED_OTHER" and granted["rt_memory_locked"] is False
    strerror = os.strerror(errno.EPERM)
    assert granted["rt_refused"] == f"SCHED_FIFO: {strerror}; mlockall: {strerror}; timer slack: {strerror}"


def test_realtime_granted_is_in_force_inside_and_undone_after():
    before = os.sched_getscheduler(0), os.sched_getparam(0).sched_priority
    with rtsched.realtime_thread(True) as granted:
        inside = os.sched_getscheduler(0), os.sched_getparam(0).sched_priority
    after = os.sched_getscheduler(0), os.sched_getparam(0).sched_priority
    expected = (os.SCHED_FIFO, rtsched.FIFO_PRIORITY) if granted["rt_scheduler"] == "SCHED_FIFO" else before
    assert inside == expected and after == before
    assert granted["rt_refused"] is None or granted["rt_refused"].split(":")[0] in {"SCHED_FIFO", "mlockall",
                                                                                    "timer slack"}


def test_realtime_not_asked_changes_nothing():
    before = os.sched_getscheduler(0)
    with rtsched.realtime_thread(False) as granted:
        assert os.sched_getscheduler(0) == before
    assert granted == {"rt_scheduler": "SCHED_OTHER", "rt_priority": 0, "rt_memory_locked": False,
                       "rt_timer_slack_ns": None, "rt_refused": "not asked"}


def test_sigterm_sends_failsafe_and_leaves_a_complete_log(tmp_path):
    log_path, stats_path = tmp_path / "ecu.asc", tmp_path / "ecu.json"
    process = subprocess.Popen([sys.executable, "-m", "ecuboost", "ecu", "--interface", "virtual",
                                "--channel", new_virtual_channel(), "--log", str(log_path), "--stats", str(stats_path)],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert b"running on virtual" in process.stderr.readline()
    time.sleep(0.5)
    process.send_signal(signal.SIGTERM)
    out, err = process.communicate(timeout=30)
    assert process.returncode == 128 + signal.SIGTERM, err.decode()
    assert err.decode().splitlines()[-1].startswith("ecuboost ecu: interrupted by SIGTERM")
    stats = json.loads(stats_path.read_text())
    frames = list(can.LogReader(str(log_path)))
    assert len(frames) == stats["link_sent"] > 20
    codec = bus_map().codec
    commands = [codec["WastegateCmd"].decode(bytes(m.data)) for m in frames if m.arbitration_id == 0x100]
    failsafe = load_calibration().failsafe_duty
    assert len(commands) == stats["ticks"] + 1
    assert all(c["wg_dc"] == failsafe for c in commands)  # nobody sent sensors: fail-safe throughout
    assert frames[-1].arbitration_id == 0x130
    assert codec["EcuStatus"].decode(bytes(frames[-1].data))["ecu_mode"] == 3


def test_plant_process_runs_in_real_time_and_stops(tmp_path):
    stats_path = tmp_path / "plant.json"
    result = subprocess.run([sys.executable, "-m", "ecuboost", "plant", "--interface", "virtual", "--channel",
                             new_virtual_channel(), "--duration", "0.5", "--warmup", "0.1", "--stats", str(stats_path)],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    stats = json.loads(stats_path.read_text())
    # 1 ms steps caught up in whole steps up to the last tick, never beyond 0.5 s
    assert 400 < stats["plant_steps"] <= 500
    assert stats["link_sent"] >= 40 + 20 + 20  # EngineSensors every 10 ms, the others every 20 ms
