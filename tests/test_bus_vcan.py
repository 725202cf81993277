"""The two-process bench and the ECU process on a real SocketCAN vcan0 (run inside the hil/ guest)."""

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import can
import pytest

from ecuboost.hil.signals import bus_map
from ecuboost.hil.metrics import METRIC_KEYS
from ecuboost.calibration import load_calibration

pytestmark = pytest.mark.vcan

CHANNEL = "vcan0"


@pytest.fixture(autouse=True)
def _vcan():
    if not Path("/sys/class/net", CHANNEL).exists():
        pytest.fail(f"{CHANNEL} does not exist: run these tests with hil/guest-run or after hil/setup-vcan.sh")


def test_two_process_bench_on_vcan0(tmp_path):
    out = tmp_path / "run"
    result = subprocess.run([sys.executable, "-m", "ecuboost", "bench", "--scenario", "bench_short",
                             "--interface", "socketcan", "--channel", CHANNEL, "-o", str(out)],
                            capture_output=True, text=True, timeout=900)
    assert result.returncode == 0, result.stderr
    metrics = json.loads((out / "metrics.json").read_text())
    assert set(METRIC_KEYS) <= set(metrics)
    assert metrics["mode"] == "plant and ECU processes"
    assert metrics["frames_logged"] == metrics["frames_sent"]          # nothing lost
    assert metrics["frames_rejected"] == 0
    assert metrics["latency_p50_ms"] is not None and metrics["latency_p50_ms"] > 0
    assert len(metrics["steps"]) == 1 and metrics["steps"][0]["to_kPa"] == 170.0
    assert metrics["overshoot_kPa"] is not None and metrics["rise_time_s"] is not None


def test_ecu_process_on_vcan0_sends_failsafe_on_sigterm(tmp_path):
    codec = bus_map().codec
    with can.Bus(interface="socketcan", channel=CHANNEL) as listener:
        process = subprocess.Popen([sys.executable, "-m", "ecuboost", "ecu", "--interface", "socketcan",
                                    "--channel", CHANNEL, "--stats", str(tmp_path / "ecu.json")],
                                   stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        assert b"running on socketcan" in process.stderr.readline()
        time.sleep(1.0)
        process.send_signal(signal.SIGTERM)
        process.communicate(timeout=60)
        assert process.returncode == 0
        frames = list(iter(lambda: listener.recv(0.2), None))
    stats = json.loads((tmp_path / "ecu.json").read_text())
    ours = [m for m in frames if m.arbitration_id in (0x100, 0x130, 0x131)]
    assert len(ours) == stats["link_sent"]
    last_cmd = [m for m in ours if m.arbitration_id == 0x100][-1]
    assert codec["WastegateCmd"].decode(bytes(last_cmd.data))["wg_dc"] == load_calibration().failsafe_duty
    assert codec["EcuStatus"].decode(bytes(ours[-1].data))["ecu_mode"] == 3
