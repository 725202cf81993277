"""Real-time runner: drift-free deadlines t0 + k·Ts, deadline misses, SIGTERM of an ECU process."""

import json
import signal
import subprocess
import sys
import time
import uuid

import can

from ecuboost.bus.codec import Codec
from ecuboost.bus.database import load_database
from ecuboost.bus.lockstep import virtual_link
from ecuboost.bus.peer import Peer
from ecuboost.bus.realtime import StopFlag, run_realtime
from ecuboost.bus.timing import TickStats
from ecuboost.calibration import load_calibration


class Ticker(Peer):
    """Records its tick times; one tick (number ``slow_at``) takes ``slow_s``."""

    def __init__(self, period_s, slow_at=None, slow_s=0.0):
        super().__init__(virtual_link(f"t-{uuid.uuid4()}"), Codec(load_database()))
        self.period_s, self.slow_at, self.slow_s = period_s, slow_at, slow_s
        self.times, self.wall = [], []
        self.stats = TickStats(period_s)

    def on_tick(self, t, late_s):
        self.times.append(t)
        self.wall.append(time.monotonic())
        self.stats.record(late_s)
        if len(self.times) == self.slow_at:
            time.sleep(self.slow_s)


def test_deadlines_are_on_the_grid_and_do_not_drift():
    peer = Ticker(0.005)
    run_realtime(peer, StopFlag(), duration_s=0.5)
    assert peer.times == [k * 0.005 for k in range(len(peer.times))]
    assert len(peer.times) == 101
    # wall time of the last tick is t0 + 100·Ts, not 100·(Ts + overhead)
    elapsed = peer.wall[-1] - peer.wall[0]
    assert abs(elapsed - 0.5) < 0.004
    assert peer.stats.deadline_misses == 0


def test_an_overrun_counts_misses_and_skips_to_the_next_slot():
    peer = Ticker(0.01, slow_at=10, slow_s=0.035)
    run_realtime(peer, StopFlag(), duration_s=0.3)
    # tick 10 at 0.09 s ran 35 ms, until 0.125 s: slots 0.10 and 0.11 are lost, the next tick is 0.12
    assert peer.stats.deadline_misses == 2
    k = [round(t / 0.01) for t in peer.times]
    assert k[:10] == list(range(10)) and k[10] == 12
    assert all(b - a == 1 for a, b in zip(k[10:], k[11:]))


def test_sigterm_sends_failsafe_and_leaves_a_complete_log(tmp_path):
    log_path, stats_path = tmp_path / "ecu.asc", tmp_path / "ecu.json"
    process = subprocess.Popen([sys.executable, "-m", "ecuboost", "ecu", "--interface", "virtual",
                                "--channel", f"t-{uuid.uuid4()}", "--log", str(log_path), "--stats", str(stats_path)],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert b"running on virtual" in process.stderr.readline()
    time.sleep(0.5)
    process.send_signal(signal.SIGTERM)
    out, err = process.communicate(timeout=30)
    assert process.returncode == 0, err.decode()
    stats = json.loads(stats_path.read_text())
    frames = list(can.LogReader(str(log_path)))
    assert len(frames) == stats["link_sent"] > 20
    codec = Codec(load_database())
    commands = [codec["WastegateCmd"].decode(bytes(m.data)) for m in frames if m.arbitration_id == 0x100]
    failsafe = load_calibration().failsafe_duty
    assert len(commands) == stats["ticks"] + 1
    assert all(c["wg_dc"] == failsafe for c in commands)  # nobody sent sensors: fail-safe throughout
    assert frames[-1].arbitration_id == 0x130
    assert codec["EcuStatus"].decode(bytes(frames[-1].data))["ecu_mode"] == 3
