"""XCP on CAN: pyxcp as the master against the ECU peer's slave on python-can's virtual bus, with the
plant and the driver closing the loop in real time; the A2L parsed by pya2ldb."""

import logging
import struct
import threading
import time
import tomllib

import pytest
import tomli_w
from pyxcp.config import create_application_from_config
from pyxcp.daq_stim import DaqList, DaqOnlinePolicy
from pyxcp.master import Master
from pyxcp.types import XcpResponseError

import xcprepeat

from ecuboost.calibration import load_calibration, write_calibration
from ecuboost.calibration.spec import FIELDS
from ecuboost.can.link import BusLink, open_bus
from ecuboost.cli import main
from ecuboost.hil.a2l import a2l_text
from ecuboost.hil.bench import start_duty
from ecuboost.hil.driver import DriverPeer
from ecuboost.hil.ecu import EcuPeer
from ecuboost.hil.lockstep import new_virtual_channel
from ecuboost.hil.plant import PlantPeer, settled_plant
from ecuboost.hil.realtime import StopFlag, run_realtime
from ecuboost.hil.signals import bus_map
from ecuboost.plant import Conditions, load_plant_parameters

MASTER, SLAVE = 0x700, 0x701
POINT = {"p_ref": 150.0, "N": 3500.0, "throttle": 100.0}


class Samples(DaqOnlinePolicy):
    """Keeps every DAQ sample: (arrival time s, values)."""

    def __init__(self, lists):
        super().__init__(lists, logger=logging.getLogger("daq"))  # a logger: no pyxcp application from sys.argv
        self.pid_off = False
        self.rows = []

    def initialize(self):
        """Nothing to open."""

    def finalize(self):
        """Nothing to close."""

    def on_daq_list(self, daq_list, ts0, ts1, payload):
        self.rows.append((time.perf_counter(), list(payload)))


def _link(channel):
    return BusLink(lambda: open_bus("virtual", channel))


@pytest.fixture(scope="module")
def cal_path(tmp_path_factory):
    """The shipped calibration with every key of the spec written out, so each has a value to compare."""
    cal = load_calibration()
    doc = {}
    for field in FIELDS:
        (doc.setdefault(field.section, {}) if field.section else doc)[field.name] = field.rule.to_toml(
            getattr(cal, field.attr))
    path = tmp_path_factory.mktemp("cal") / "cal.toml"
    path.write_text(tomli_w.dumps(doc))
    assert load_calibration(path).to_dict() == cal.to_dict()
    return path


@pytest.fixture(scope="module")
def bench(cal_path):
    """ECU (with XCP), plant and driver in real time on one virtual channel; yields (ecu, channel)."""
    channel = new_virtual_channel()
    signal_map, cal = bus_map(), load_calibration(cal_path)
    duty = start_duty(cal, POINT)
    model = settled_plant(load_plant_parameters(), Conditions(warmup_s=3.0), POINT["N"], 100.0, duty)
    plant = PlantPeer(_link(channel), signal_map, model, N_rpm=POINT["N"], duty_pct=duty)
    driver = DriverPeer(_link(channel), signal_map, lambda t: POINT)
    ecu = EcuPeer(_link(channel), signal_map, cal, xcp_ids=(MASTER, SLAVE))
    stop = StopFlag()
    threads = [threading.Thread(target=run_realtime, args=(peer, stop)) for peer in (plant, driver, ecu)]
    for thread in threads:
        thread.start()
    time.sleep(0.5)
    yield ecu, channel
    stop.set()
    for thread in threads:
        thread.join()


@pytest.fixture(scope="module")
def a2l(tmp_path_factory, cal_path):
    """The A2L of the default calibration, parsed by pya2ldb: (characteristics, axes, measurements) by name."""
    import pya2l
    import pya2l.model as model

    path = tmp_path_factory.mktemp("a2l") / "ecu.a2l"
    assert main(["a2l", "--cal", str(cal_path), "-o", str(path)]) == 0
    session = pya2l.import_a2l(str(path), in_memory=True, progress_bar=False, loglevel="ERROR")
    characteristics = {c.name: c for c in session.query(model.Characteristic).all()}
    axes = {a.name: a for a in session.query(model.AxisPts).all()}
    measurements = {m.name: m.ecu_address.address for m in session.query(model.Measurement).all()}
    return characteristics, axes, measurements, path


def _master(channel, policy=None):
    app = create_application_from_config({"Transport": {"CAN": {
        "interface": "virtual", "channel": channel, "can_id_master": MASTER, "can_id_slave": SLAVE}},
        "General": {"disable_error_handling": True}}, log_level=logging.ERROR)
    return Master("can", config=app, policy=policy)


def _upload(x, address, n):
    x.setMta(address)
    return x.fetch(n)  # UPLOADs of at most 255 bytes, answered in slave block mode


def _doubles(x, address, count):
    return list(struct.unpack(f"<{count}d", _upload(x, address, 8 * count)))


def _write(x, address, data):
    """DOWNLOAD ``data`` at ``address`` in 6-byte commands, each answered (pyxcp's push() does not wait)."""
    x.setMta(address)
    for i in range(0, len(data), 6):
        xcprepeat.download(x, data[i:i + 6])


def test_connect_identifies_the_ecu_and_its_resources(bench):
    ecu, channel = bench
    with _master(channel) as x:
        answer = x.connect()
        assert answer.resource.daq and answer.resource.calpag and answer.maxCto == 8 and answer.maxDto == 8
        assert answer.commModeBasic.byteOrder == "INTEL"
        assert not x.getStatus().sessionStatus.daqRunning
        x.getCommModeInfo()
        ident = x.getId(0)
        assert x.upload(ident.length) == b"ecuboost boost ECU"
        x.disconnect()


def test_a2l_addresses_hold_the_calibration_values(bench, a2l, cal_path):
    # every CHARACTERISTIC / AXIS_PTS of the parsed A2L, uploaded over XCP, equals the value in the TOML file
    ecu, channel = bench
    characteristics, axes, _, _ = a2l
    doc = tomllib.loads(cal_path.read_text())

    def value(key):
        section, _, name = key.rpartition(".")
        return (doc[section] if section else doc)[name]

    checked = 0
    with _master(channel) as x:
        x.connect()
        for name, c in characteristics.items():
            if c.type == "VALUE" and name.endswith("]"):
                key, index = name[:-1].split("[")
                expected = [value(key)[int(index)]]
            elif c.type == "VALUE":
                expected = [float(value(name))]  # a flag is stored as 1.0 / 0.0
            elif c.type == "CURVE":
                expected = value(name)["value"]
            else:  # MAP: one row per N, p_ref fastest
                expected = [cell for row in value(name) for cell in row]
            assert _doubles(x, c.address, len(expected)) == expected, name
            checked += 1
        for name, a in axes.items():
            key = name[:-2] if name.endswith(".N") else name
            expected = value(key)["N"] if name.endswith(".N") else value(key)
            assert _doubles(x, a.address, a.maxAxisPoints) == expected, name
            checked += 1
        x.disconnect()
    assert checked == len(characteristics) + len(axes) >= 25


def test_daq_runs_at_the_tick_and_a_new_kp_acts_from_the_next_tick(bench, a2l, cal_path):
    ecu, channel = bench
    characteristics, axes, measurements, _ = a2l
    kp = characteristics["pid.Kp"]
    points = axes["pid.Kp.N"].maxAxisPoints
    daq = Samples([DaqList(name="terms", event_num=0, stim=False, enable_timestamps=False, priority=0, prescaler=1,
                           measurements=[(t, measurements[t], 0, "F32") for t in ("u", "P", "Kp")])])
    with _master(channel, daq) as x:
        x.connect()
        x.getCommModeInfo()
        daq.setup()
        ticks_before = ecu.ticks
        daq.start()
        time.sleep(1.0)
        before = len(daq.rows)
        _write(x, kp.address, struct.pack(f"<{points}d", *[0.9] * points))
        after = len(daq.rows)
        time.sleep(0.3)
        daq.stop()
        ticks = ecu.ticks - ticks_before
        x.disconnect()
    rows = daq.rows
    old_kp = rows[before - 1][1][2]
    table = tomllib.loads(cal_path.read_text())["pid"]["Kp"]
    assert old_kp == pytest.approx(table["value"][table["N"].index(POINT["N"])], abs=1e-6)  # Kp0 at 3500 rpm
    assert all(r[1][2] == pytest.approx(0.9, abs=1e-6) for r in rows[after:]) and len(rows) - after >= 10
    assert all(r[1][2] == pytest.approx(old_kp, abs=1e-6) for r in rows[before - 5:before])
    assert ecu.cal.Kp.value == (0.9,) * points
    # one sample per tick: every tick between start and stop sent its DAQ list
    assert abs(len(rows) - ticks) <= 2
    span = rows[-1][0] - rows[0][0]
    # The rate is reported, not asserted: on a loaded host the ECU's own clock falls behind, and
    # what DAQ must do is send one sample per tick that ran (asserted above).
    print(f"DAQ: {len(rows)} samples for {ticks} ticks, {(len(rows) - 1) / span:.1f} Hz (tick {1 / ecu.cal.Ts:g} Hz)")


def test_an_invalid_value_is_refused_and_never_reaches_the_tick(bench, a2l, tmp_path):
    ecu, channel = bench
    characteristics = a2l[0]
    e1, e2 = characteristics["gain_schedule.e1"], characteristics["gain_schedule.e2"]
    params = ecu.controller.params.copy()
    with _master(channel) as x:
        x.connect()
        with pytest.raises(XcpResponseError, match="OUT_OF_RANGE"):
            _write(x, e2.address, struct.pack("<d", ecu.cal.e1 - 1.0))  # e2 must stay above e1
        assert _doubles(x, e2.address, 1) == [ecu.cal.e2]
        _write(x, e1.address, struct.pack("<d", 4.0))
        assert _doubles(x, e1.address, 1) == [4.0]
        x.disconnect()
    assert (ecu.controller.params == params).sum() == params.size - 1 and ecu.cal.e1 == 4.0
    stats = ecu.stats()
    assert stats["xcp_cal_refused"] == 1 and stats["xcp_cal_commits"] >= 1
    write_calibration(ecu.cal, tmp_path / "after_xcp.toml")
    assert load_calibration(tmp_path / "after_xcp.toml").e1 == 4.0


def test_xcp_round_trip_time(bench, a2l):
    ecu, channel = bench
    address = a2l[0]["gain_schedule.e2"].address
    with _master(channel) as x:
        x.connect()
        started = time.perf_counter()
        answers = {bytes(x.shortUpload(4, address)) for _ in range(200)}
        round_trip_ms = (time.perf_counter() - started) / 200 * 1e3
        x.disconnect()
    print(f"XCP SHORT_UPLOAD round trip on the virtual bus: {round_trip_ms:.3f} ms")  # reported, not asserted
    assert answers == {struct.pack("<d", ecu.cal.e2)[:4]}
