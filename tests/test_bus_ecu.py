"""The ECU peer on the virtual bus: closed loop, fail-safe on missing sensors, rejected frames unused,
every frame sent in the log, bus errors survived by reconnecting."""


import can
from can.interfaces.virtual import VirtualBus
import pytest

from ecuboost.hil.driver import DriverPeer
from ecuboost.hil.ecu import FAULT_SENSOR_TIMEOUT, MODE_CLOSED_LOOP, MODE_FAILSAFE, EcuPeer
from ecuboost.can.link import BusLink, open_bus
from ecuboost.hil.lockstep import Recorder, close_lockstep, new_virtual_channel, run_lockstep, virtual_link
from ecuboost.hil.peer import Peer
from ecuboost.hil.signals import bus_map
from ecuboost.calibration import load_calibration
from ecuboost.controller import Controller


class Sensors(Peer):
    """Scripted plant stand-in: EngineSensors every 10 ms with p_ic(t), silent during ``gap``, and
    a bad frame of each kind every ``bad_every`` ticks."""

    period_s = 0.01

    def __init__(self, link, signal_map, p_ic, gap=(), bad_every=0):
        super().__init__(link, signal_map, sim_clock=True)
        self.p_ic, self.gap, self.bad_every, self.k = p_ic, gap, bad_every, 0

    def values(self, t):
        return {"p_ic": self.p_ic(t), "N": 3000, "throttle": 100.0, "p_amb": 100.0, "CmdEcho": 0}

    def on_tick(self, t, late_s):
        self.k += 1
        if self.gap and self.gap[0] <= t < self.gap[1]:
            return
        self.send("EngineSensors", self.values(t), t)
        if self.bad_every and self.k % self.bad_every == 0:
            self._send_bad(t)

    def _send_bad(self, t):
        mc = self.codec["EngineSensors"]
        wrong = self.values(t)
        wrong["p_ic"] = 399.0  # would drive the controller hard if it were used
        counter = self.last_counter("EngineSensors")
        good_next = bytearray(mc.encode_protected(wrong, counter + 1))
        bad_crc = bytes(good_next[:1]) + bytes([good_next[1]]) + bytes([good_next[2] ^ 0xFF]) + bytes(good_next[3:])
        frames = [
            bad_crc,                                   # CRC wrong
            mc.encode_protected(wrong, counter),       # counter repeated
            bytes(mc.encode_protected(wrong, counter + 1)[:6]),  # DLC 6
        ]
        for data in frames:
            self.link.send(can.Message(arbitration_id=0x110, is_extended_id=False, data=data, timestamp=t))
        self.link.send(can.Message(arbitration_id=0x555, is_extended_id=False, data=bytes(8), timestamp=t))


def _p_ic(t):
    return 120.0 + 20.0 * (t > 0.3)


def _run(tmp_path, duration=1.0, **sensor_kw):
    channel = new_virtual_channel()
    signal_map = bus_map()
    codec = signal_map.codec
    cal = load_calibration()
    tmp_path.mkdir(parents=True, exist_ok=True)
    log_path = tmp_path / "bus.asc"
    recorder = Recorder(virtual_link(channel, can.Logger(str(log_path))), signal_map, sim_clock=True)
    driver = DriverPeer(virtual_link(channel), signal_map, lambda t: {"p_ref": 150.0, "N": 3000, "throttle": 100.0},
                        sim_clock=True)
    sensors = Sensors(virtual_link(channel), signal_map, _p_ic, **sensor_kw)
    ecu = EcuPeer(virtual_link(channel), signal_map, cal, sim_clock=True)
    duties = []
    peers = [recorder, driver, sensors, ecu]
    run_lockstep(peers, duration, after_step=lambda: duties.append((ecu.ticks, ecu.duty, ecu.mode)))
    close_lockstep(peers, duration)
    return ecu, [peer.link for peer in peers], log_path, codec, cal


def _ticks(duties):
    seen, out = set(), []
    for k, duty, mode in duties:
        if k not in seen:
            seen.add(k)
            out.append((duty, mode))
    return out


def test_closed_loop_duty_is_the_controller_on_the_newest_valid_frame(tmp_path):
    ecu, links, log_path, codec, cal = _run(tmp_path)
    assert ecu.mode != MODE_FAILSAFE
    log = [m for m in can.LogReader(str(log_path)) if m.arbitration_id == 0x100]
    duties = [codec["WastegateCmd"].decode(bytes(m.data))["wg_dc"] for m in log]
    # the same controller fed what the ECU saw: the sensor frame sent just before each tick, p_ref 150 kPa
    reference = Controller(cal)
    expected = [reference.step(150.0, _p_ic(k * 0.01), 3000) for k in range(101)]
    assert duties[:101] == pytest.approx([round(d, 2) for d in expected], abs=0.006)


def test_sensor_gap_gives_failsafe_flags_it_and_recovers(tmp_path):
    ecu, links, log_path, codec, cal = _run(tmp_path, gap=(0.40, 0.50))
    frames = list(can.LogReader(str(log_path)))
    cmd = [(m.timestamp, codec["WastegateCmd"].decode(bytes(m.data))["wg_dc"]) for m in frames
           if m.arbitration_id == 0x100]
    status = [(m.timestamp, codec["EcuStatus"].decode(bytes(m.data))) for m in frames if m.arbitration_id == 0x130]
    timeout = ecu.timeouts_s["p_ic"]
    # last sensors at 0.39 s: fail-safe from the first tick more than the timeout later until frames return
    failsafe = [t for t, d in cmd if 0.39 + timeout < t - 1e-9 and t < 0.50 - 1e-9]
    assert failsafe and all(d == cal.failsafe_duty for t, d in cmd if t in failsafe)
    closed_before = [d for t, d in cmd if 0.2 < t < 0.39 + timeout - 1e-9]
    assert all(d != cal.failsafe_duty for d in closed_before)
    flagged = [s for t, s in status if 0.39 + timeout + 0.02 < t < 0.50]
    assert flagged and all(s["ecu_faults"] & FAULT_SENSOR_TIMEOUT and s["ecu_mode"] == MODE_FAILSAFE
                           for s in flagged)
    after = [s for t, s in status if 0.6 < t < 0.95]
    assert after and all(s["ecu_mode"] == MODE_CLOSED_LOOP and not s["ecu_faults"] & FAULT_SENSOR_TIMEOUT
                         for s in after)
    assert ecu.stats()["frames_rejected"] == 0


def test_bad_frames_are_counted_and_never_used(tmp_path):
    clean = _run(tmp_path / "a")[2]
    ecu, links, dirty, codec, cal = _run(tmp_path / "b", bad_every=7)
    def duties(path):
        return [bytes(m.data)[2:] for m in can.LogReader(str(path)) if m.arbitration_id == 0x100]
    assert duties(dirty) == duties(clean)
    injected = 100 // 7
    assert ecu.validator.rejected == {"remote_frame": 0, "extended_id": 0, "wrong_dlc": injected,
                                      "bad_crc": injected, "counter_repeat": injected, "counter_jump": 0,
                                      "out_of_range": 0}
    assert ecu.validator.ignored == injected  # 0x555 is no message of the contract: other traffic, not a fault
    status = [codec["EcuStatus"].decode(bytes(m.data)) for m in can.LogReader(str(dirty))
              if m.arbitration_id == 0x130]
    assert status[-1]["frames_rejected"] == 3 * injected


def test_every_frame_sent_is_in_the_log(tmp_path):
    ecu, links, log_path, codec, cal = _run(tmp_path, bad_every=5)
    logged = list(can.LogReader(str(log_path)))
    sent = sum(link.sent for link in links[1:])
    assert len(logged) == sent and sent > 300
    # the ECU's closing frames (fail-safe command, SHUTDOWN status) are the last of its frames
    last_cmd = [m for m in logged if m.arbitration_id == 0x100][-1]
    assert codec["WastegateCmd"].decode(bytes(last_cmd.data))["wg_dc"] == cal.failsafe_duty
    last_status = [m for m in logged if m.arbitration_id == 0x130][-1]
    assert codec["EcuStatus"].decode(bytes(last_status.data))["ecu_mode"] == 3


class FlakyBus(VirtualBus):
    """A virtual bus whose n-th send raises, as a bus-off would."""

    def __init__(self, fail_at, **kw):
        super().__init__(**kw)
        self.fail_at, self.count = fail_at, 0

    def send(self, msg, timeout=None):
        self.count += 1
        if self.count == self.fail_at:
            raise can.CanOperationError("bus-off (injected)")
        super().send(msg, timeout)


def test_bus_error_is_logged_and_the_link_reconnects_with_backoff(caplog):
    channel = new_virtual_channel()
    now = [0.0]
    opened = []

    def factory():
        bus = FlakyBus(3 if not opened else 0, channel=channel)
        opened.append(bus)
        return bus

    link = BusLink(factory, clock=lambda: now[0])
    listener = open_bus("virtual", channel)
    msg = can.Message(arbitration_id=0x100, is_extended_id=False, data=bytes(4))
    assert link.send(msg) and link.send(msg)
    assert not link.send(msg)                      # third send: bus-off
    assert link.bus_errors == 1 and not link.up
    assert "bus-off" in caplog.text
    assert not link.send(msg)                      # still inside the back-off
    now[0] += 0.06
    assert link.send(msg) and link.reconnects == 1 and len(opened) == 2
    received = [listener.recv(0) for _ in range(4)]
    assert sum(m is not None for m in received) == 3
    link.close()
    link.close()
    listener.shutdown()


def test_link_as_a_context_manager_closes_bus_and_log_even_on_an_exception(tmp_path):
    log_path = tmp_path / "frames.asc"
    channel = "link-context-test"
    with pytest.raises(RuntimeError):
        with BusLink(lambda: can.Bus(interface="virtual", channel=channel), logger=can.Logger(str(log_path))) as link:
            link.send(can.Message(arbitration_id=0x123, data=b"\x01\x02", is_extended_id=False))
            raise RuntimeError("stop")
    assert link.bus is None and link.logger is None
    frames = list(can.LogReader(str(log_path)))
    assert [(f.arbitration_id, bytes(f.data)) for f in frames] == [(0x123, b"\x01\x02")]
