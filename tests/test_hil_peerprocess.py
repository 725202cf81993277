"""The peer processes the bench starts (``python -m ecuboost.hil.peerprocess``): exit codes and their files."""

import json
import signal
import subprocess
import sys

import numpy as np
import pytest

from ecuboost.calibration import load_calibration, write_calibration
from ecuboost.controller import read_learned, zero_table
from ecuboost.hil.lockstep import new_virtual_channel
from ecuboost.hil.peerspec import BusEnd, EcuSpec, PlantSpec, to_json
from ecuboost.plant import Conditions


def _start(name, spec) -> subprocess.Popen:
    """Start the peer process ``name`` on ``spec``; its stderr is read as text."""
    return subprocess.Popen([sys.executable, "-m", "ecuboost.hil.peerprocess", name, to_json(spec)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_ends_the_plant_with_130_or_143_and_partial_stats(signum, tmp_path):
    stats = tmp_path / "plant.json"
    bus = BusEnd("virtual", new_virtual_channel(), stats_path=str(stats), duration_s=600.0)
    process = _start("plant", PlantSpec(bus, Conditions(warmup_s=0.1)))
    assert "ecuboost plant: running on virtual" in process.stderr.readline()
    process.send_signal(signum)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 128 + signum, err
    assert err.splitlines() == [f"ecuboost plant: interrupted by {signal.Signals(signum).name}: plant stopped; "
                                "stats written"]
    counters = json.loads(stats.read_text())
    assert counters["partial"] is True and 0.0 < counters["ran_s"] < 600.0


def test_the_ecu_writes_its_learned_table_when_a_signal_ends_it(tmp_path):
    cal_path, learned = tmp_path / "cal.toml", tmp_path / "learned.toml"
    cal = load_calibration().updated({"feedforward_adaptation": {"enabled": True}}, "adapting")
    write_calibration(cal, cal_path)
    bus = BusEnd("virtual", new_virtual_channel(), stats_path=str(tmp_path / "ecu.json"))
    process = _start("ecu", EcuSpec(bus, str(cal_path), learned_path=str(learned)))
    assert "ecuboost ecu: running on virtual" in process.stderr.readline()
    process.send_signal(signal.SIGTERM)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 143, err
    assert err.splitlines() == ["ecuboost ecu: interrupted by SIGTERM: ecu stopped; stats written"]
    # alone on the bus the ECU holds its fail-safe duty and learns nothing: the new table is all zeros
    assert np.array_equal(read_learned(learned, cal), zero_table(cal))
    assert json.loads((tmp_path / "ecu.json").read_text())["partial"] is False  # no duration: a signal is its end


def test_a_bad_spec_ends_the_process_with_one_line_and_code_2():
    result = subprocess.run([sys.executable, "-m", "ecuboost.hil.peerprocess", "ecu", '{"bus": 1}'],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert result.stderr == "ecuboost ecu: error: ecu spec.bus: expected a JSON object\n"


def test_the_argv_the_bench_builds_starts_peers_that_run_to_their_duration(tmp_path):
    from ecuboost.hil.bench import _peer_command
    from ecuboost.hil.scenario import load_bench_setup, scenario_path

    setup = load_bench_setup(scenario_path("bench_short"))
    processes = {}
    for name in ("plant", "ecu"):
        bus = BusEnd("virtual", new_virtual_channel(), stats_path=str(tmp_path / f"{name}.json"), duration_s=0.3)
        argv = _peer_command(name, setup, load_calibration(), bus)
        processes[name] = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    for name, process in processes.items():
        _, err = process.communicate(timeout=120)
        assert process.returncode == 0, err
        counters = json.loads((tmp_path / f"{name}.json").read_text())
        assert counters["partial"] is False and counters["ran_s"] == pytest.approx(0.3, abs=0.05)
