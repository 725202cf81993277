"""The XCP slave as a boundary: hostile command sequences against the ECU peer's slave, in process.

Every test builds the slave over a real controller's memory (no bus) and drives it with raw CTO
payloads; whatever the master sends, every command is answered, the controller's parameters stay a
packed calibration the tick can run, and only declared characteristics change.
"""

import math
import re
import struct

import numpy as np
import pytest

from ecuboost.calibration import load_calibration
from ecuboost.controller import Controller, layout
from ecuboost.hil import xcp
from ecuboost.hil import xcpaddress as codes
from ecuboost.hil.a2l import a2l_text
from ecuboost.hil.xcpaddress import STAGE_TIMEOUT_S
from ecuboost.hil.xcpecu import XcpEndpoint
from ecuboost.hil.xcpmemory import CAL_BASE, CAL_ELEMENT, MEAS_BASE, header_index, unpack

OK, ERR = 0xFF, 0xFE


@pytest.fixture
def ecu():
    """A controller on the shipped calibration and its XCP endpoint, connected."""
    controller = Controller(load_calibration())
    endpoint = XcpEndpoint(controller)
    assert endpoint.slave.command(bytes([xcp.CONNECT, 0]))[0][0] == OK
    return controller, endpoint.slave


def _address(index) -> int:
    return CAL_BASE + CAL_ELEMENT * index


def _set_mta(slave, address, now=0.0):
    return slave.command(bytes([xcp.SET_MTA, 0, 0, 0]) + struct.pack("<I", address), now)


def _download(slave, data, now=0.0):
    return slave.command(bytes([xcp.DOWNLOAD, len(data)]) + data, now)


def _write_double(slave, index, value, now=0.0, parts=(6, 2)) -> list:
    """Write float64 ``value`` at packed ``index`` in DOWNLOADs of ``parts`` bytes; return every answer."""
    data = struct.pack("<d", value)
    answers = _set_mta(slave, _address(index), now)
    start = 0
    for n in parts:
        answers += _download(slave, data[start:start + n], now)
        start += n
    return answers


def _codes(answers) -> list:
    return [a[1] if a[0] == ERR else None for a in answers]


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf, 1e9, -1.0, 0.0])
def test_the_packed_header_is_write_protected_and_the_controller_unchanged(ecu, value):
    controller, slave = ecu
    before = controller.params.copy()
    for name in layout.HEADER_NAMES[header_index("KP_OFF"):]:
        answers = _write_double(slave, header_index(name), value)
        assert codes.ERR_WRITE_PROTECTED in _codes(answers), name
    assert np.array_equal(controller.params, before, equal_nan=True)
    assert slave.stats["handler_faults"] == 0


def test_a_vector_with_a_huge_table_length_is_refused_before_any_table_is_read(ecu):
    controller, _ = ecu
    params = controller.params.copy()
    params[header_index("FF_DUTY_LEN")] = 1e9
    with pytest.raises(Exception, match="offsets, lengths and layout marker"):
        unpack(params, controller.cal)
    params[header_index("FF_DUTY_LEN")] = math.nan
    with pytest.raises(Exception, match="offsets, lengths and layout marker"):
        unpack(params, controller.cal)


def _declared_elements(text) -> set:
    """Return the packed indices the A2L ``text`` declares as CHARACTERISTIC or AXIS_PTS."""
    indices = set()
    blocks = re.findall(r'/begin (CHARACTERISTIC|AXIS_PTS) \S+ "[^"]*" (.*?)/end \1', text, flags=re.S)
    for kind, body in blocks:
        words = body.split()
        if kind == "AXIS_PTS":
            address, count = int(words[0], 16), int(words[5])
        else:
            address = int(words[1], 16)
            axes = [int(n) for n in re.findall(r"AXIS_DESCR COM_AXIS NO_INPUT_QUANTITY \S+ (\d+)", body)]
            count = math.prod(axes)
        first = (address - CAL_BASE) // CAL_ELEMENT
        indices.update(range(first, first + count))
    return indices


def test_the_writable_elements_are_exactly_the_a2l_characteristics(ecu):
    controller, slave = ecu
    declared = _declared_elements(a2l_text(controller.cal, 0x700, 0x701))
    assert len(declared) > 30
    assert slave.memory.writable.writable == declared


def test_a_valid_write_in_two_downloads_reaches_the_controller(ecu):
    controller, slave = ecu
    answers = _write_double(slave, header_index("U_HI"), 85.0)
    assert _codes(answers) == [None, None, None]
    assert controller.cal.u_hi == 85.0 and slave.stats["cal_commits"] == 1


def test_an_abandoned_half_download_times_out_and_later_writes_reach_the_controller(ecu):
    controller, slave = ecu
    _write_double(slave, header_index("U_HI"), 85.0, now=0.0, parts=(6,))  # the last 2 bytes never come
    assert controller.cal.u_hi != 85.0
    slave.expire(STAGE_TIMEOUT_S / 2)
    assert slave.stats["cal_discarded"] == 0
    slave.expire(STAGE_TIMEOUT_S + 0.5)  # the tick's own check
    assert slave.stats["cal_discarded"] == 1
    answers = _write_double(slave, header_index("E1"), 4.0, now=STAGE_TIMEOUT_S + 0.6)
    assert _codes(answers) == [None, None, None]
    assert controller.cal.e1 == 4.0 and controller.cal.u_hi != 85.0


def test_a_write_elsewhere_drops_the_unfinished_one_at_once(ecu):
    controller, slave = ecu
    _write_double(slave, header_index("U_HI"), 85.0, parts=(6,))
    answers = _write_double(slave, header_index("E1"), 4.0)
    assert _codes(answers) == [None, None, None]
    assert controller.cal.e1 == 4.0 and slave.stats["cal_discarded"] == 1
    assert float(controller.params[header_index("U_HI")]) == load_calibration().u_hi


def test_a_download_count_beyond_the_frame_is_a_syntax_error(ecu):
    controller, slave = ecu
    _set_mta(slave, _address(header_index("U_HI")))
    answers = slave.command(bytes([xcp.DOWNLOAD, 6, 1, 2]))
    assert _codes(answers) == [codes.ERR_CMD_SYNTAX]
    assert _codes(_write_double(slave, header_index("U_HI"), 80.0)) == [None, None, None]
    assert controller.cal.u_hi == 80.0


def _configure_daq(slave, entries=((MEAS_BASE, 4),)) -> None:
    for command in ([xcp.FREE_DAQ, 0], [xcp.ALLOC_DAQ, 0, 1, 0], [xcp.ALLOC_ODT, 0, 0, 0, 1],
                    [xcp.ALLOC_ODT_ENTRY, 0, 0, 0, 0, len(entries)], [xcp.SET_DAQ_PTR, 0, 0, 0, 0, 0]):
        assert slave.command(bytes(command))[0][0] == OK
    for address, size in entries:
        assert slave.command(bytes([xcp.WRITE_DAQ, 0xFF, size, 0]) + struct.pack("<I", address))[0][0] == OK
    assert slave.command(bytes([xcp.SET_DAQ_LIST_MODE, 0, 0, 0, 0, 0, 1, 0]))[0][0] == OK


@pytest.mark.parametrize("command", [
    [xcp.ALLOC_ODT_ENTRY, 0, 0, 0, 0, 3], [xcp.ALLOC_ODT, 0, 0, 0, 1], [xcp.SET_DAQ_PTR, 0, 0, 0, 0, 0],
    [xcp.WRITE_DAQ, 0xFF, 4, 0, 0, 0, 2, 0], [xcp.SET_DAQ_LIST_MODE, 0, 0, 0, 0, 0, 1, 0]])
def test_a_running_daq_list_is_not_reconfigured_and_keeps_sampling(ecu, command):
    _, slave = ecu
    _configure_daq(slave)
    assert slave.command(bytes([xcp.START_STOP_DAQ_LIST, 1, 0, 0]))[0][0] == OK
    assert _codes(slave.command(bytes(command))) == [codes.ERR_DAQ_ACTIVE]
    packets = slave.event(0)
    assert len(packets) == 1 and len(packets[0]) == 5


def test_counts_are_bounded_before_anything_is_allocated(ecu):
    _, slave = ecu
    assert _codes(slave.command(bytes([xcp.ALLOC_DAQ, 0, 0xFF, 0xFF]))) == [codes.ERR_MEMORY_OVERFLOW]
    assert slave.daq == []
    assert slave.command(bytes([xcp.ALLOC_DAQ, 0, 1, 0]))[0][0] == OK
    assert slave.command(bytes([xcp.ALLOC_ODT, 0, 0, 0, 1]))[0][0] == OK
    assert _codes(slave.command(bytes([xcp.ALLOC_ODT_ENTRY, 0, 0, 0, 0, 255]))) == [codes.ERR_MEMORY_OVERFLOW]


def test_an_exception_inside_a_handler_is_an_error_answer_counted(ecu):
    controller, slave = ecu

    def broken(cal):
        raise OverflowError("from a hook")

    slave.memory.commit.__self__.on_change = broken
    answers = _write_double(slave, header_index("U_HI"), 85.0)
    assert _codes(answers) == [None, None, codes.ERR_GENERIC]
    assert slave.stats["handler_faults"] == 1
    assert slave.command(bytes([xcp.GET_STATUS]))[0][0] == OK


PIDS = sorted(xcp.XcpSlave(None, (0, 0), [])._by_pid)
HOSTILE_VALUES = (math.nan, math.inf, -math.inf, 1e308, 1e9, -5.0, 0.0, 2.0, 50.0, 150.0)


def test_a_flood_of_writes_gets_busy_within_a_tick_and_the_repeated_command_commits_after_it(ecu):
    controller, slave = ecu
    slave.commit_budget_s = 1e-9  # any commit uses the tick's budget up: one per tick
    values = [4.0 + 0.01 * k for k in range(200)]
    answers = [_codes(_write_double(slave, header_index("E1"), v)) for v in values]
    assert answers[0] == [None, None, None] and controller.cal.e1 == 4.0
    assert all(a == [None, None, codes.ERR_CMD_BUSY] for a in answers[1:])
    assert slave.stats["cal_commits"] == 1 and slave.stats["cal_busy"] == 199
    _set_mta(slave, _address(header_index("E1")))
    _download(slave, struct.pack("<d", 9.5)[:6])
    assert _codes(_download(slave, struct.pack("<d", 9.5)[6:])) == [codes.ERR_CMD_BUSY]
    slave.tick_started(0.01)
    assert _codes(_download(slave, struct.pack("<d", 9.5)[6:])) == [None]  # the repeat: the MTA did not move
    assert controller.cal.e1 == 9.5


def _random_command(rng) -> bytes:
    """Return a hostile command: a known PID most often, fields random, lengths 0 to 8 bytes."""
    pid = int(rng.choice(PIDS)) if rng.random() < 0.9 else int(rng.integers(0, 256))
    body = rng.integers(0, 256, size=int(rng.integers(0, 8))).astype(np.uint8).tobytes()
    if pid in (xcp.SET_MTA, xcp.SHORT_UPLOAD, xcp.WRITE_DAQ) and rng.random() < 0.7:
        base = int(rng.choice([CAL_BASE, MEAS_BASE, 0x30000]))
        offset = CAL_ELEMENT * int(rng.integers(0, 210)) if base == CAL_BASE else int(rng.integers(0, 40))
        body = body[:3].ljust(3, b"\0") + struct.pack("<I", base + offset)
    return bytes([pid]) + body


def _random_write(rng) -> list:
    """Return a SET_MTA and DOWNLOADs of a hostile float64 at a random calibration element, maybe cut short."""
    data = struct.pack("<d", float(rng.choice(HOSTILE_VALUES)))
    commands = [bytes([xcp.SET_MTA, 0, 0, 0]) + struct.pack("<I", CAL_BASE + CAL_ELEMENT * int(rng.integers(0, 210)))]
    cut = int(rng.choice([2, 6, 8, 8, 8]))
    for start in range(0, cut, 6):
        part = data[start:min(start + 6, cut)]
        commands.append(bytes([xcp.DOWNLOAD, len(part)]) + part)
    return commands


def _campaign(ecu, seed, commands) -> None:
    controller, slave = ecu
    rng = np.random.default_rng(seed)
    now = 0.0
    for _ in range(commands):
        now += float(rng.exponential(0.05))
        sequence = _random_write(rng) if rng.random() < 0.3 else [_random_command(rng)]
        for command in sequence:
            answers = slave.command(command, now)
            assert all(1 <= len(a) <= xcp.MAX_CTO and a[0] in (OK, ERR) for a in answers)
        for packet in slave.event(0):
            assert 1 <= len(packet) <= xcp.MAX_DTO
        slave.tick_started(now)
        if not slave.connected:
            slave.command(bytes([xcp.CONNECT, 0]), now)
    assert slave.stats["handler_faults"] == 0, slave.stats
    assert slave.stats["cal_commits"] > 0 and slave.stats["cal_refused"] > 0 and slave.stats["cal_discarded"] > 0
    cal = unpack(controller.params.copy(), controller.cal)  # still a packed calibration
    assert np.array_equal(layout.pack(cal), controller.params)
    duty = controller.step(150.0, 140.0, 3500.0)
    assert math.isfinite(duty)


def test_a_seeded_hostile_campaign_is_answered_and_leaves_a_runnable_controller(ecu):
    _campaign(ecu, seed=24, commands=4000)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(10))
def test_a_long_hostile_campaign_is_answered_and_leaves_a_runnable_controller(ecu, seed):
    _campaign(ecu, seed=seed, commands=60_000)


class _HostileMaster:
    """A bus peer sending ``per_tick`` hostile XCP commands every 10 ms, and counting the ECU's duty frames."""

    period_s = 0.01

    def __init__(self, link, seed, per_tick, command_id):
        self.link, self.per_tick, self.command_id = link, per_tick, command_id
        self.rng = np.random.default_rng(seed)
        self.duty_frames = []
        self.answers = 0

    def on_tick(self, t, late_s):
        import can

        for _ in range(self.per_tick):
            sequence = _random_write(self.rng) if self.rng.random() < 0.3 else [_random_command(self.rng)]
            for data in sequence:
                self.link.send(can.Message(arbitration_id=0x700, is_extended_id=False, data=data, timestamp=t))

    def on_frame(self, msg, t):
        if msg.arbitration_id == self.command_id:
            self.duty_frames.append(t)
        elif msg.arbitration_id == 0x701:
            self.answers += 1

    def close(self, t):
        self.link.close()


def test_the_ecu_peer_under_a_hostile_xcp_master_sends_its_duty_every_tick(tmp_path):
    from ecuboost.hil.bench import start_duty
    from ecuboost.hil.driver import DriverPeer
    from ecuboost.hil.ecu import EcuPeer
    from ecuboost.hil.lockstep import close_lockstep, new_virtual_channel, run_lockstep, virtual_link
    from ecuboost.hil.plant import PlantPeer, settled_plant
    from ecuboost.hil.scenario import load_bench_setup, scenario_path

    setup = load_bench_setup(scenario_path("bench_short"))
    signal_map, cal = setup.signal_map(), load_calibration()
    start = setup.profile(0.0)
    duty = start_duty(cal, start)
    channel = new_virtual_channel()
    model = settled_plant(setup.plant_parameters(), setup.conditions, start["N"], start["throttle"], duty)
    plant = PlantPeer(virtual_link(channel), signal_map, model, operating_point=setup.profile, N_rpm=start["N"],
                      throttle_pct=start["throttle"], duty_pct=duty, sim_clock=True)
    driver = DriverPeer(virtual_link(channel), signal_map, setup.profile, sim_clock=True)
    ecu = EcuPeer(virtual_link(channel), signal_map, cal, sim_clock=True, xcp_ids=(0x700, 0x701))
    command_id = signal_map.codec[signal_map.bindings["wg_dc"].message].frame_id
    master = _HostileMaster(virtual_link(channel), seed=5, per_tick=20, command_id=command_id)
    peers = [driver, plant, ecu, master]
    try:
        end = run_lockstep(peers, 2.0)
    finally:
        close_lockstep(peers, 2.0)
    stats = ecu.stats()
    assert end == 2.0 and ecu.ticks == 201
    assert len(master.duty_frames) >= 201  # one duty command per tick (and the parting one)
    assert np.allclose(np.diff(master.duty_frames[:201]), 0.01)
    assert stats["xcp_commands"] >= 201 * 20 and stats["xcp_handler_faults"] == 0 and master.answers > 0
    assert stats["xcp_cal_commits"] > 0  # valid hostile values do reach the controller (fail-safe ticks may follow)
