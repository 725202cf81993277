"""python-can's socketcan interface on a real vcan0: round trips between two sockets, kernel filters."""

import threading
import time
from pathlib import Path

import can
import numpy as np
import pytest

pytestmark = pytest.mark.vcan

CHANNEL = "vcan0"
PING_ID, PONG_ID, OTHER_ID = 0x1A0, 0x1A1, 0x1A2


@pytest.fixture(autouse=True)
def _vcan():
    if not Path("/sys/class/net", CHANNEL).exists():
        pytest.fail(f"{CHANNEL} does not exist: run these tests with hil/guest-run or after hil/setup-vcan.sh")


def _echo(bus: can.BusABC, count: int, done: threading.Event) -> None:
    """Answer each of count PING_ID frames with a PONG_ID frame carrying the same data."""
    answered = 0
    while answered < count and not done.is_set():
        msg = bus.recv(timeout=0.5)
        if msg is not None:
            bus.send(can.Message(arbitration_id=PONG_ID, data=msg.data, is_extended_id=False))
            answered += 1


def test_round_trip_between_two_sockets_loses_and_reorders_nothing():
    count = 300
    done = threading.Event()
    with can.Bus(interface="socketcan", channel=CHANNEL,
                 can_filters=[{"can_id": PONG_ID, "can_mask": 0x7FF}]) as ecu, \
         can.Bus(interface="socketcan", channel=CHANNEL,
                 can_filters=[{"can_id": PING_ID, "can_mask": 0x7FF}]) as peer:
        echo = threading.Thread(target=_echo, args=(peer, count, done), daemon=True)
        echo.start()
        latencies_s = []
        try:
            for k in range(count):
                data = k.to_bytes(4, "little") + bytes([k % 256] * 4)
                t0 = time.perf_counter()
                ecu.send(can.Message(arbitration_id=PING_ID, data=data, is_extended_id=False))
                reply = ecu.recv(timeout=5.0)
                latencies_s.append(time.perf_counter() - t0)
                assert reply is not None, f"no reply to ping {k} within 5 s"
                assert (reply.arbitration_id, bytes(reply.data)) == (PONG_ID, data), f"ping {k}"
        finally:
            done.set()
            echo.join(timeout=5.0)
    p50_ms, p99_ms = 1e3 * np.percentile(latencies_s, [50, 99])
    # Reported, not asserted: under emulation on a shared machine the timing says how loaded the
    # host is, not whether the bus works (bench/bus.py measures it against a baseline).
    print(f"python-can socketcan round trip on {CHANNEL}: p50 {p50_ms:.3f} ms, p99 {p99_ms:.3f} ms")
    assert len(latencies_s) == count


def test_kernel_filter_passes_only_the_selected_id():
    with can.Bus(interface="socketcan", channel=CHANNEL,
                 can_filters=[{"can_id": PING_ID, "can_mask": 0x7FF}]) as rx, \
         can.Bus(interface="socketcan", channel=CHANNEL) as tx:
        for k in range(5):
            tx.send(can.Message(arbitration_id=OTHER_ID, data=[k], is_extended_id=False))
            tx.send(can.Message(arbitration_id=PING_ID, data=[k], is_extended_id=False))
        got = [rx.recv(timeout=5.0) for _ in range(5)]
        assert rx.recv(timeout=0.2) is None
    assert [(m.arbitration_id, bytes(m.data)) for m in got] == [(PING_ID, bytes([k])) for k in range(5)]


def test_own_frames_come_back_only_when_asked():
    with can.Bus(interface="socketcan", channel=CHANNEL, receive_own_messages=True) as own, \
         can.Bus(interface="socketcan", channel=CHANNEL) as quiet:
        own.send(can.Message(arbitration_id=OTHER_ID, data=b"\x01\x02", is_extended_id=False))
        quiet.send(can.Message(arbitration_id=OTHER_ID, data=b"\x03", is_extended_id=False))
        seen_by_own = [own.recv(timeout=5.0) for _ in range(2)]
        seen_by_quiet = quiet.recv(timeout=5.0)
        assert quiet.recv(timeout=0.2) is None
    assert sorted(bytes(m.data) for m in seen_by_own) == [b"\x01\x02", b"\x03"]
    assert bytes(seen_by_quiet.data) == b"\x01\x02"
