"""MDF4 bench logs: every frame in an MDF4 bus log, the DBC's signals decoded beside them with names
and units, and the log read back by the bench's decoder and by analyze's loader."""

from pathlib import Path

import can
import numpy as np
import pytest
from asammdf import MDF

from ecuboost.logs import read_log, read_raw
from ecuboost.cli import main
from ecuboost.hil.bench import run_bench
from ecuboost.hil.scenario import load_bench_setup, scenario_path
from ecuboost.measured import read_measured

FOREIGN = Path(__file__).parent / "data" / "foreign"


@pytest.fixture(scope="module")
def mf4_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("mf4")
    metrics = run_bench(load_bench_setup(scenario_path("bench_short")), out, log_format="mf4")
    return out, metrics


def test_every_frame_sent_is_in_the_mdf4_bus_log(mf4_run):
    out, metrics = mf4_run
    frames = list(can.LogReader(str(out / "bus.mf4")))
    assert metrics["log"] == "bus.mf4"
    assert len(frames) == metrics["frames_sent"] == metrics["frames_logged"]
    assert sum(metrics["frames_rejected_in_log"].values()) == 0


def test_decoded_signals_carry_the_dbc_names_and_units(mf4_run):
    out, _ = mf4_run
    with MDF(str(out / "bus.mf4")) as mdf:
        p_ic = mdf.get("p_ic")
        wg_dc = mdf.get("wg_dc")
        assert (p_ic.unit, wg_dc.unit) == ("kPa", "%")
        # the same frames decoded by hand: bytes 2-3 of EngineSensors (0x110), 0.01 kPa per bit
        raw = [int.from_bytes(bytes(m.data)[2:4], "little") * 0.01 for m in can.LogReader(str(out / "bus.mf4"))
               if m.arbitration_id == 0x110]
        assert p_ic.samples == pytest.approx(raw, abs=1e-9)
    run = read_measured(out / "run.csv")
    assert run["p_ic"][-1] == pytest.approx(raw[-1], abs=1e-9)


def test_analyze_loader_decodes_the_mdf4_bus_log(mf4_run):
    # the one log reader knows the file by content (an MDF4 file of CAN frames) and decodes every frame
    # through the signal map, one row per EngineSensors frame
    out, _ = mf4_run
    path = out / "bus.mf4"
    assert read_raw(path).kind == "canlog"
    data = read_log(path)
    frames = list(can.LogReader(str(path)))
    assert data.info["frames"]["logged"] == len(frames) and "ignored" not in data.info["frames"]
    sensors = [int.from_bytes(bytes(m.data)[2:4], "little") * 0.01 for m in frames if m.arbitration_id == 0x110]
    assert set(np.round(data["p_ic"], 6)) <= set(np.round(sensors, 6))
    assert data["p_ic"][-1] == pytest.approx(sensors[-1], abs=1e-6)


def test_foreign_bench_writes_mdf4_with_its_own_names_and_units(tmp_path):
    code = main(["bench", "--scenario", "bench_short", "--dbc", str(FOREIGN / "student_ecu.dbc"),
                 "--signals", str(FOREIGN / "student_ecu_signals.toml"), "--log-format", "mf4",
                 "-o", str(tmp_path)])
    assert code == 0
    with MDF(str(tmp_path / "bus.mf4")) as mdf:
        assert mdf.get("MAP").unit == "hPa" and mdf.get("BoostTarget").unit == "psi"
        run = read_measured(tmp_path / "run.csv")
        assert mdf.get("MAP").samples[-1] / 10.0 == pytest.approx(run["p_ic"][-1], abs=1e-6)
