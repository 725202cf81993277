"""Two processes on a real vcan0 (run inside the hil/ guest): the bench on a foreign DBC, and pyxcp
against the XCP slave of an `ecuboost ecu --xcp` process over SocketCAN."""

import json
import logging
import signal
import struct
import subprocess
import sys
import time
from pathlib import Path

import can
import pytest

from ecuboost.calibration import load_calibration
from ecuboost.controller import layout

import xcprepeat

pytestmark = pytest.mark.vcan

CHANNEL = "vcan0"
FOREIGN = Path(__file__).parent / "data" / "foreign"
CAL_BASE, MEAS_BASE = 0x10000, 0x20000  # the addresses `ecuboost a2l` writes (tests/test_hil_xcp.py checks them)


@pytest.fixture(autouse=True)
def _vcan():
    if not Path("/sys/class/net", CHANNEL).exists():
        pytest.fail(f"{CHANNEL} does not exist: run these tests with hil/guest-run or after hil/setup-vcan.sh")


def test_two_process_bench_closes_the_loop_on_a_foreign_dbc(tmp_path):
    result = subprocess.run([sys.executable, "-m", "ecuboost", "bench", "--scenario", "bench_short",
                             "--interface", "socketcan", "--channel", CHANNEL,
                             "--dbc", str(FOREIGN / "student_ecu.dbc"),
                             "--signals", str(FOREIGN / "student_ecu_signals.toml"), "-o", str(tmp_path)],
                            capture_output=True, text=True, timeout=1500)  # an emulated guest under load is slow
    assert result.returncode == 0, result.stderr[-2000:]
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["mode"] == "plant and ECU processes" and metrics["frames_rejected"] == 0
    assert len(metrics["steps"]) == 1 and metrics["steps"][0]["to_kPa"] == pytest.approx(170.0, abs=0.07)
    assert metrics["rise_time_s"] is not None  # the loop closes over vcan0 (timing depends on the emulation)
    frames = list(can.LogReader(str(tmp_path / "bus.blf")))
    assert {m.arbitration_id for m in frames} >= {0x2C0, 0x5F0, 0x3A0}  # the foreign IDs


def _master(channel):
    from pyxcp.config import create_application_from_config
    from pyxcp.master import Master

    app = create_application_from_config({"Transport": {"CAN": {
        "interface": "socketcan", "channel": channel, "can_id_master": 0x700, "can_id_slave": 0x701}},
        "General": {"disable_error_handling": True}}, log_level=logging.ERROR)
    return Master("can", config=app)


def test_pyxcp_calibrates_an_ecu_process_over_socketcan(tmp_path):
    from pyxcp.types import XcpResponseError

    cal_out = tmp_path / "after.toml"
    process = subprocess.Popen([sys.executable, "-m", "ecuboost", "ecu", "--interface", "socketcan",
                                "--channel", CHANNEL, "--xcp", "--xcp-cal-out", str(cal_out),
                                "--stats", str(tmp_path / "ecu.json")], stderr=subprocess.PIPE)
    try:
        assert b"running on socketcan" in process.stderr.readline()
        e1 = CAL_BASE + 8 * layout.P_E1
        e2 = CAL_BASE + 8 * layout.P_E2
        with _master(CHANNEL) as x:
            x.connect()
            x.getCommModeInfo()
            x.setMta(e1)
            assert struct.unpack("<d", x.upload(8))[0] == load_calibration().e1
            x.setMta(e1)
            for chunk in (struct.pack("<d", 3.5)[:6], struct.pack("<d", 3.5)[6:]):
                xcprepeat.download(x, chunk)
            with pytest.raises(XcpResponseError, match="OUT_OF_RANGE"):
                x.setMta(e2)
                xcprepeat.download(x, struct.pack("<d", 1.0)[:6])
                xcprepeat.download(x, struct.pack("<d", 1.0)[6:])
            started = time.perf_counter()
            for _ in range(100):
                x.shortUpload(4, MEAS_BASE)
            print(f"XCP round trip over vcan0: {(time.perf_counter() - started) * 10:.3f} ms")
            x.disconnect()
    finally:
        process.send_signal(signal.SIGTERM)
        _, err = process.communicate(timeout=60)
    assert process.returncode == 128 + signal.SIGTERM, err  # a peer ended by SIGTERM exits 143, log and stats written
    saved = load_calibration(cal_out)
    assert saved.e1 == 3.5 and saved.e2 == load_calibration().e2
    stats = json.loads((tmp_path / "ecu.json").read_text())
    assert stats["xcp_cal_refused"] == 1 and stats["xcp_errors"] >= 1
