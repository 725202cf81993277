"""A bus flood does not stop the ECU's tick: an in-process ECU on python-can's virtual bus, flooded at
5,000 frames/s with XCP GET_STATUS commands or foreign frames it must answer or ignore, keeps sending
its duty command on every tick slot. Counted, not timed: the runner's clock is simulated and each
frame handled costs OVERLOAD_COST_S of it, more than 1/5,000 s, so the ECU cannot keep up with the
flood (the overload seen on a loaded host: 20,000 GET_STATUS in 4-6 s silenced the duty)."""

import can
import pytest

from ecuboost.calibration import load_calibration
from ecuboost.hil.ecu import EcuPeer
from ecuboost.hil.lockstep import new_virtual_channel, virtual_link
from ecuboost.hil.realtime import LATE_FRAMES_MAX, StopFlag, run_realtime
from ecuboost.hil.signals import bus_map
from ecuboost.hil.xcpecu import MASTER_ID

FLOOD_PER_S = 5000
OVERLOAD_COST_S = 250e-6
"""Simulated time (s) the ECU takes per received frame: 1.25 s of work per second of flood."""
RUN_S = 1.0
GET_STATUS = bytes([0xFD])
CONNECT = bytes([0xFF, 0x00])


class SimulatedTime:
    """The runner's monotonic clock (s): moves when the ECU waits on the bus or handles a frame."""

    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now

    def sleep(self, seconds):
        self.now += seconds


class FloodedLink:
    """The ECU's virtual-bus link; the flood is put on the bus as simulated time reaches each frame's arrival.

    A received frame costs OVERLOAD_COST_S; a wait with nothing arrived lets its timeout pass. The
    commands the ECU sends are kept with their simulated send time.
    """

    def __init__(self, link, flood_link, clock, frames):
        self.link, self.flood_link, self.clock = link, flood_link, clock
        self.frames = list(frames)  # (arrival s, can.Message), in arrival order
        self.sent = []

    def __getattr__(self, name):
        return getattr(self.link, name)

    def _arrive_until(self, t_s):
        while self.frames and self.frames[0][0] <= t_s:
            arrival, msg = self.frames.pop(0)
            msg.timestamp = arrival
            self.flood_link.send(msg)

    def recv(self, timeout_s):
        self._arrive_until(self.clock.now + timeout_s)
        msg = self.link.recv(0.0)
        if msg is None:
            self.clock.now += timeout_s
            return None
        self.clock.now = max(self.clock.now, msg.timestamp) + OVERLOAD_COST_S
        return msg

    def send(self, msg):
        self.sent.append((self.clock.now, msg.arbitration_id))
        return self.link.send(msg)


def _flood(frame_id, payload):
    """CONNECT, then ``payload`` on ``frame_id`` at FLOOD_PER_S for RUN_S (arrival s, frame)."""
    frames = [(0.0, can.Message(arbitration_id=MASTER_ID, is_extended_id=False, data=CONNECT))]
    n = int(FLOOD_PER_S * RUN_S)
    return frames + [(k / FLOOD_PER_S, can.Message(arbitration_id=frame_id, is_extended_id=False, data=payload))
                     for k in range(1, n + 1)]


def _flooded_ecu(frames):
    """Run an XCP-enabled ECU at the calibration's Ts for RUN_S under ``frames``; return (ecu, link)."""
    channel = new_virtual_channel()
    clock = SimulatedTime()
    cal = load_calibration()
    ecu = EcuPeer(virtual_link(channel), bus_map(), cal, xcp_ids=(MASTER_ID, MASTER_ID + 1))
    flooded = FloodedLink(ecu.link, virtual_link(channel), clock, frames)
    ecu.link = flooded
    run_realtime(ecu, StopFlag(), duration_s=RUN_S, clock=clock, sleep=clock.sleep)
    flooded.flood_link.close()
    return ecu, flooded


@pytest.mark.parametrize("kind", ["get_status", "foreign"])
def test_the_duty_command_stays_on_its_deadline_under_a_flood(kind):
    frames = _flood(MASTER_ID, GET_STATUS) if kind == "get_status" else _flood(0x555, bytes(8))
    ecu, link = _flooded_ecu(frames)
    Ts = ecu.period_s
    command_id = ecu.codec[ecu.command_message].frame_id
    commands = [t for t, frame_id in link.sent if frame_id == command_id][:-1]  # the last: the parting fail-safe
    slots = int(round(RUN_S / Ts)) + 1
    stats = ecu.stats()
    assert stats["ticks"] == len(commands) == slots - stats["deadline_misses"]
    assert stats["deadline_misses"] <= 0.01 * slots
    # each command leaves within its own slot: at most LATE_FRAMES_MAX frames' work after the deadline
    lateness = [t - k * Ts for k, t in enumerate(commands)]
    assert max(lateness) <= (LATE_FRAMES_MAX + 1) * OVERLOAD_COST_S + 1e-9
    # the flood was handled as far as time allowed, and counted; the rest waited
    assert stats["input_late_limited_slots"] + stats["input_limited_slots"] > 0.5 * slots
    handled = stats["xcp_commands"] if kind == "get_status" else stats["frames_ignored"]
    assert 0.5 * FLOOD_PER_S * RUN_S < handled < FLOOD_PER_S * RUN_S
