"""vcan0 interop with tools no one here wrote: can-utils' cansend/candump, cantools' decoder, python-can's log reader."""

import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import can
import cantools
import pytest
from cantools.autosar import compute_profile2_crc

from ecuboost.can.database import native_map_path
from ecuboost.hil.signals import bus_map
from ecuboost.can.validation import FrameValidator

pytestmark = pytest.mark.vcan

ROOT = Path(__file__).resolve().parents[1]
DBC = ROOT / "dbc" / "ecuboost.dbc"
CHANNEL = "vcan0"
MARKER_ID = 0x7FF  # not in the DBC: brackets the frames under test in candump's log


@pytest.fixture(scope="module")
def db():
    return cantools.database.load_file(str(DBC))


@pytest.fixture(scope="module", autouse=True)
def _vcan_and_tools():
    if not Path("/sys/class/net", CHANNEL).exists():
        pytest.fail(f"{CHANNEL} does not exist: run these tests with hil/guest-run or after hil/setup-vcan.sh")
    missing = [tool for tool in ("cansend", "candump", "stdbuf") if shutil.which(tool) is None]
    if missing:
        pytest.fail(f"missing tools {missing}: install Debian's can-utils (hil/install-guest-deps.sh)")


def _cansend(frame: str) -> None:
    """Send one frame given in cansend's ID#HEX notation on vcan0."""
    subprocess.run(["cansend", CHANNEL, frame], check=True, timeout=10)


def _wait_for(path: Path, pattern: str, timeout_s: float, poke=None) -> None:
    """Wait until candump's log at path contains pattern, calling poke() between looks."""
    deadline = time.monotonic() + timeout_s
    while pattern not in path.read_text():
        if time.monotonic() > deadline:
            raise AssertionError(f"{pattern!r} never reached {path}")
        if poke is not None:
            poke()
        time.sleep(0.05)


def _candump(tmp_path: Path, send) -> Path:
    """Run candump -L on vcan0 around send(); return a log holding only the frames send() put on the bus."""
    raw = tmp_path / "candump-raw.log"
    with raw.open("w") as out:
        dump = subprocess.Popen(["stdbuf", "-oL", "candump", "-L", CHANNEL], stdout=out)
    try:
        start = f"{MARKER_ID:03X}#01"
        _wait_for(raw, start, 20.0, poke=lambda: _cansend(start))
        send()
        _cansend(f"{MARKER_ID:03X}#02")
        _wait_for(raw, f"{MARKER_ID:03X}#02", 20.0)
    finally:
        dump.terminate()
        dump.wait(timeout=10)
    lines = raw.read_text().splitlines()
    last_start = max(i for i, line in enumerate(lines) if line.endswith(f"{MARKER_ID:03X}#01"))
    stop = next(i for i, line in enumerate(lines) if line.endswith(f"{MARKER_ID:03X}#02"))
    log = tmp_path / "candump.log"
    log.write_text("".join(line + "\n" for line in lines[last_start + 1 : stop]))
    return log


def _cantools_decode(log: Path) -> list[tuple[str, dict[str, str]]]:
    """Decode a candump -L log with `python -m cantools decode --single-line`; return (message, {signal: text})."""
    with log.open() as stdin:
        proc = subprocess.run(
            [sys.executable, "-m", "cantools", "decode", "--single-line", str(DBC)],
            stdin=stdin, capture_output=True, text=True, check=True, timeout=120,
        )
    decoded = []
    for line in proc.stdout.splitlines():
        match = re.search(r":: (\w+)\((.*)\)$", line)
        assert match, f"cantools decode printed an undecoded line: {line!r}"
        signals = dict(item.split(": ", 1) for item in match.group(2).split(", "))
        decoded.append((match.group(1), signals))
    return decoded


def _data_ids(db, name: str) -> list[int]:
    """The E2E profile 2 DataIDList of message name, from its DBC attribute."""
    return [int(x, 16) for x in db.get_message_by_name(name).dbc.attributes["E2EDataIDList"].value.split()]


def test_cansend_boost_request_decodes_with_cantools(db, tmp_path):
    # p_ref 150.00 kPa at 0.01 kPa/bit is raw 15000 = 0x3A98, little-endian in bytes 2..3;
    # the alive counter 12 sits in the low nibble of byte 1.
    counter = 12
    body = bytes([counter, 0x98, 0x3A])
    crc = compute_profile2_crc(b"\x00" + body, _data_ids(db, "BoostRequest")[counter])
    frame = f"{db.get_message_by_name('BoostRequest').frame_id:03X}#{crc:02X}{body.hex().upper()}"

    log = _candump(tmp_path, lambda: _cansend(frame))

    assert len(log.read_text().splitlines()) == 1
    [(name, signals)] = _cantools_decode(log)
    assert name == "BoostRequest"
    assert signals == {"CRC": str(crc), "Counter": str(counter), "p_ref": "150.0 kPa"}


def test_python_can_frames_seen_by_candump_and_both_decoders(db, tmp_path):
    message = db.get_message_by_name("EngineSensors")
    sent = [
        {"CRC": 0, "Counter": k, "CmdEcho": (k + 3) % 16, "p_ic": 100.0 + 7.25 * k,
         "N": 1500 + 250 * k, "throttle": 10.0 + 4.5 * k, "p_amb": 98.75}
        for k in range(8)
    ]
    frames = [can.Message(arbitration_id=message.frame_id, data=message.encode(s), is_extended_id=False) for s in sent]

    def send():
        with can.Bus(interface="socketcan", channel=CHANNEL) as bus:
            for frame in frames:
                bus.send(frame)

    log = _candump(tmp_path, send)

    decoded = _cantools_decode(log)
    assert [name for name, _ in decoded] == ["EngineSensors"] * len(sent)
    for want, (_, got) in zip(sent, decoded):
        assert float(got["p_ic"].split()[0]) == pytest.approx(want["p_ic"], abs=0.005)
        assert int(got["N"].split()[0]) == want["N"]
        assert float(got["throttle"].split()[0]) == pytest.approx(want["throttle"], abs=0.05)
        assert int(got["Counter"]) == want["Counter"]
    read_back = list(can.LogReader(str(log)))
    assert [(m.arbitration_id, bytes(m.data)) for m in read_back] == [(f.arbitration_id, bytes(f.data)) for f in frames]
    assert all(b.timestamp >= a.timestamp for a, b in zip(read_back, read_back[1:]))


def test_cansend_frame_received_by_python_can(db):
    frame_id = db.get_message_by_name("WastegateCmd").frame_id
    with can.Bus(interface="socketcan", channel=CHANNEL,
                 can_filters=[{"can_id": frame_id, "can_mask": 0x7FF}]) as bus:
        _cansend(f"{frame_id:03X}#5A031027")
        got = bus.recv(timeout=10.0)
    assert got is not None, "no frame from cansend within 10 s"
    assert (got.arbitration_id, bytes(got.data), got.is_extended_id) == (frame_id, bytes.fromhex("5A031027"), False)
    assert db.decode_message(frame_id, got.data)["wg_dc"] == pytest.approx(100.0)


def test_ecu_validator_takes_cansend_frames_and_rejects_a_bad_crc(db):
    # Frames from can-utils, E2E header computed by cantools, received over vcan0 by python-can:
    # the ECU's receiver accepts the good ones (consecutive counters) and refuses the corrupted one.
    message = db.get_message_by_name("BoostRequest")
    data_ids = _data_ids(db, "BoostRequest")
    validator = FrameValidator(bus_map(DBC, native_map_path()).codec, accept=("BoostRequest",))

    def frame(counter, p_ref_raw, crc_flip=0):
        body = bytes([counter]) + p_ref_raw.to_bytes(2, "little")
        crc = compute_profile2_crc(b"\x00" + body, data_ids[counter]) ^ crc_flip
        return f"{message.frame_id:03X}#{crc:02X}{body.hex().upper()}"

    sent = [frame(14, 16000), frame(15, 16550), frame(0, 17000, crc_flip=0x01), frame(1, 17000)]
    with can.Bus(interface="socketcan", channel=CHANNEL,
                 can_filters=[{"can_id": message.frame_id, "can_mask": 0x7FF}]) as bus:
        for text in sent:
            _cansend(text)
        received = [bus.recv(timeout=10.0) for _ in sent]
    assert all(msg is not None for msg in received), "a cansend frame did not arrive within 10 s"
    results = [validator.check(msg) for msg in received]
    assert [r and r[1]["p_ref"] for r in results] == [pytest.approx(160.0), pytest.approx(165.5), None, None]
    assert validator.rejected["bad_crc"] == 1
    # The frame after the corrupted one skips counter 0: a jump, refused as well.
    assert validator.rejected["counter_jump"] == 1
