"""The bench on a foreign DBC through a signal map: the same closed loop as on ecuboost.dbc within the
foreign signals' quantisation, unit conversion, multiplexing, unnamed frames ignored, bad maps refused."""

import math
from pathlib import Path

import can
import cantools
import pytest

from ecuboost.cli import main
from ecuboost.errors import BusError
from ecuboost.hil.bench import run_bench
from ecuboost.hil.lockstep import new_virtual_channel, virtual_link
from ecuboost.hil.plant import PlantPeer, settled_plant
from ecuboost.hil.scenario import load_bench_setup, scenario_path
from ecuboost.hil.signals import bus_map
from ecuboost.calibration import load_calibration
from ecuboost.measured import read_measured
from ecuboost.plant import Conditions, load_plant_parameters

DATA = Path(__file__).parent / "data" / "foreign"
DBC = DATA / "student_ecu.dbc"
SIGNALS = DATA / "student_ecu_signals.toml"
PSI_KPA = 6.894757293168361  # 1 psi = 0.45359237 kg · 9.80665 m/s² / (0.0254 m)² = 6.894757293 kPa
HPA_KPA = 0.1


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    out = tmp_path_factory.mktemp("foreign")
    native = run_bench(load_bench_setup(scenario_path("demo")), out / "native")
    foreign = run_bench(load_bench_setup(scenario_path("demo"), dbc_path=str(DBC), signals_path=str(SIGNALS)),
                        out / "foreign")
    return out, native, foreign


def _quantum_kPa():
    """Worst-case boost difference the foreign scalings can cause: p_ic and p_ref steps, plus one duty step
    times the plant's gain read off the calibration's feedforward map (kPa per % of duty)."""
    db = cantools.database.load_file(str(DBC))
    scale = {s.name: s.scale for m in db.messages for s in m.signals}
    cal = load_calibration()
    gain = max(abs(dp / du) for row in cal.ff_duty for dp, du in
               ((b - a, d1 - d0) for (a, b), (d0, d1) in zip(zip(cal.ff_p_ref, cal.ff_p_ref[1:]), zip(row, row[1:])))
               if du > 0)
    return scale["MAP"] * HPA_KPA + scale["BoostTarget"] * PSI_KPA + gain * scale["WgDuty"]


def test_foreign_bus_closes_the_loop_like_the_native_one(runs):
    _, native, foreign = runs
    q = _quantum_kPa()
    assert 0.05 < q < 1.0
    assert foreign["failsafe_ticks"] == 0 and foreign["frames_rejected"] == 0
    for key in ("overshoot_kPa", "steady_state_error_kPa"):
        assert foreign[key] == pytest.approx(native[key], abs=q), key
    assert foreign["iae_kPa_s"] == pytest.approx(native["iae_kPa_s"], abs=q * foreign["duration_s"])
    assert foreign["rise_time_s"] == pytest.approx(native["rise_time_s"], abs=0.0101)
    assert len(foreign["steps"]) == len(native["steps"]) == 3
    for a, b in zip(native["steps"], foreign["steps"]):
        assert b["to_kPa"] == pytest.approx(a["to_kPa"], abs=scale_psi())
        assert b["overshoot_kPa"] == pytest.approx(a["overshoot_kPa"], abs=q)


def scale_psi():
    """One step of the foreign p_ref signal in kPa (0.01 psi)."""
    return 0.01 * PSI_KPA


def _csv(value):
    """``value`` as run.csv stores it (9 significant digits), to 7 digits so both sides round alike."""
    return float(f"{float(f'{value:.9g}'):.7g}")


def test_foreign_run_is_decoded_with_converted_units(runs):
    # every CSV value is a frame's raw signal decoded by cantools, then converted by hand-worked factors
    out, _, _ = runs
    db = cantools.database.load_file(str(DBC))
    seen = {"p_ic": set(), "T_amb": set(), "w_tc": set(), "p_ref": set()}
    for msg in can.LogReader(str(out / "foreign" / "bus.blf")):
        values = db.decode_message(msg.arbitration_id, bytes(msg.data))
        if "MAP" in values:
            seen["p_ic"].add(_csv(values["MAP"] * HPA_KPA))
        if "IAT" in values:
            seen["T_amb"].add(_csv(values["IAT"] + 273.15))
        if "TurboSpeed" in values:
            seen["w_tc"].add(_csv(values["TurboSpeed"] * math.pi / 30.0))
        if "BoostTarget" in values:
            seen["p_ref"].add(_csv(values["BoostTarget"] * PSI_KPA))
    run = read_measured(out / "foreign" / "run.csv")
    for column, values in seen.items():
        decoded = {_csv(v) for v in run[column] if math.isfinite(v)}
        assert decoded and decoded <= values, column
    assert run["T_amb"][-1] == pytest.approx(298.0, abs=0.5)
    assert "p_wg" not in run.columns  # the foreign map places no p_wg


def test_frames_of_the_ecu_that_the_map_does_not_name_are_ignored_and_counted():
    signal_map = bus_map(DBC, SIGNALS)
    channel = new_virtual_channel()
    model = settled_plant(load_plant_parameters(), Conditions(warmup_s=0.01), 3000.0, 100.0, 20.0)
    plant = PlantPeer(virtual_link(channel), signal_map, model, sim_clock=True)
    heartbeat = signal_map.db.get_message_by_name("EcuHeartbeat")
    plant.on_frame(can.Message(arbitration_id=heartbeat.frame_id, is_extended_id=False,
                               data=heartbeat.encode({"Beat": 7})), 0.0)
    plant.on_frame(can.Message(arbitration_id=0x123, is_extended_id=False, data=bytes(8)), 0.0)
    command = signal_map.db.get_message_by_name("EcuCmd")
    plant.on_frame(can.Message(arbitration_id=command.frame_id, is_extended_id=False,
                               data=command.encode({"WgDuty": 42.5, "Mode": 1, "Alive": 0})), 0.001)
    assert plant.validator.ignored == 2 and plant.validator.total_rejected == 0
    assert plant.duty_pct == pytest.approx(42.5)
    plant.link.close()


def _map(tmp_path, text):
    path = tmp_path / "map.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("edit, text", [
    (lambda s: s.replace('wg_dc = "EcuCmd.WgDuty"\n', ""), "signals.wg_dc: missing"),
    (lambda s: s.replace('"EngineData.MAP"', '"EngineData.Boost"'), "signals.p_ic: signal 'Boost' is not in DBC message EngineData"),
    (lambda s: s.replace('"Request.BoostTarget"', '"Target.BoostTarget"'), "signals.p_ref: message 'Target' is not in the DBC"),
    (lambda s: s.replace('unit = "rpm"', 'unit = "kPa"'), "signals.w_tc: SimState.TurboSpeed: unit 'kPa'"),
    (lambda s: s.replace("EngineData = 10\n", ""), "EngineData has no GenMsgCycleTime"),
    (lambda s: s.replace("[cycle_ms]", 'p_ic2 = "EngineData.MAP"\n[cycle_ms]'), "signals.p_ic2: unknown quantity"),
])
def test_bad_signal_maps_exit_2_naming_the_entry(tmp_path, capsys, edit, text):
    path = _map(tmp_path, edit(SIGNALS.read_text()))
    code = main(["bench", "--scenario", "bench_short", "--dbc", str(DBC), "--signals", str(path),
                 "-o", str(tmp_path / "run")])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert text in err and "map.toml" in err
    assert not (tmp_path / "run").exists()


def test_dbc_without_signals_is_refused():
    with pytest.raises(BusError, match="--dbc and --signals go together"):
        bus_map(DBC, None)
