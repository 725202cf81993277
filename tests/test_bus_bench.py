"""The bench on the embedded default (virtual bus, lockstep): files, completeness, determinism,
agreement with the compiled closed-loop simulation, metrics against hand-worked step responses."""

import json
import math
import subprocess
import sys

import can
import numpy as np
import pytest

from ecuboost.hil.bench import run_bench
from ecuboost.hil.metrics import METRIC_KEYS, step_response_metrics
from ecuboost.hil.scenario import load_bench_setup, scenario_path
from ecuboost.calibration import default_calibration_path, load_calibration
from ecuboost.errors import ScenarioError
from ecuboost.measured import read_measured
from ecuboost.plant import load_plant_parameters
from ecuboost.sim.scenario import load_scenario
from ecuboost.sim.simulate import simulate_scenario


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    metrics = run_bench(load_bench_setup(scenario_path("bench_short")), out)
    return out, metrics


def test_run_directory_has_log_csv_metrics_and_plot(short_run):
    out, metrics = short_run
    for name in ("bus.blf", "run.csv", "metrics.json", "run.png", "ecu_stats.json", "plant_stats.json"):
        assert (out / name).stat().st_size > 0, name
    on_disk = json.loads((out / "metrics.json").read_text())
    assert list(on_disk)[:len(METRIC_KEYS)] == list(METRIC_KEYS)
    assert on_disk["interface"] == "virtual" and on_disk["deadline_misses"] == 0 and on_disk["frames_rejected"] == 0
    data = read_measured(out / "run.csv", required=("t", "p_ic", "p_ref", "wg_dc", "N", "p_wg", "u_ff", "P", "I", "D"))
    assert data["t"][0] == 0.0 and data["t"][-1] == pytest.approx(4.0)
    assert np.all(np.diff(data["t"]) == pytest.approx(0.01))


def test_every_frame_sent_is_in_the_log(short_run):
    out, metrics = short_run
    assert metrics["frames_logged"] == metrics["frames_sent"] == len(list(can.LogReader(str(out / "bus.blf"))))
    assert sum(metrics["frames_rejected_in_log"].values()) == 0


def test_csv_is_decoded_from_the_log(short_run):
    out, _ = short_run
    # p_ic is bytes 2-3 of EngineSensors, 0.01 kPa per bit; one row per timestamp, the newest frame
    newest = {}
    for m in can.LogReader(str(out / "bus.blf")):
        if m.arbitration_id == 0x110:
            newest[round(m.timestamp, 6)] = int.from_bytes(bytes(m.data)[2:4], "little") * 0.01
    data = read_measured(out / "run.csv")
    assert list(data["t"]) == pytest.approx(list(newest))
    assert data["p_ic"] == pytest.approx(list(newest.values()), abs=1e-9)


def test_embedded_bench_is_deterministic(short_run, tmp_path):
    out, _ = short_run
    run_bench(load_bench_setup(scenario_path("bench_short")), tmp_path)
    assert (tmp_path / "run.csv").read_bytes() == (out / "run.csv").read_bytes()


LONG_HOLD = """duration = 11.0
mode = "closed_loop"
warmup = 3.0
[[segment]]
t = 0.0
N = 3500.0
throttle = 100.0
p_ref = 150.0
[[segment]]
t = 8.0
p_ref = 170.0
"""


def test_bench_follows_the_compiled_closed_loop_simulation(tmp_path):
    # Same plant, controller and scenario without a bus (ecuboost.sim.simulate). The two warm up
    # differently (feedforward duty open loop here, closed loop there), so hold the first reference
    # until both have settled, then compare the step. On the bus the ECU's measurement is the frame
    # answering its previous command, one tick older than the simulation's, so the two may differ
    # by up to what p_ic changes in one tick; quantisation (0.01 kPa, 0.01 %) is far below that.
    path = tmp_path / "long_hold.toml"
    path.write_text(LONG_HOLD)
    run_bench(load_bench_setup(path), tmp_path / "run")
    sim = simulate_scenario(load_scenario(path), load_plant_parameters(), load_calibration())
    run = read_measured(tmp_path / "run" / "run.csv")
    t = np.asarray(sim["t"])
    late = t >= 7.5
    diff = np.interp(t, run["t"], run["p_ic"])[late] - np.asarray(sim["p_ic"])[late]
    one_tick = np.max(np.abs(np.diff(run["p_ic"])))  # rows are 10 ms apart
    assert one_tick > 0.1
    assert np.max(np.abs(diff)) < one_tick


def test_step_metrics_of_a_first_order_response():
    # y = r0 + Δ(1 - exp(-(t - t1)/τ)): rise 10-90 % = τ ln 9, 5 % settling = τ ln 20, no overshoot
    tau, t1 = 0.3, 1.0
    t = np.arange(0.0, 5.0, 0.0005)
    r = np.where(t < t1, 150.0, 170.0)
    y = np.where(t < t1, 150.0, 170.0 - 20.0 * np.exp(-(t - t1) / tau))
    m = step_response_metrics(t, r, y)
    assert m["rise_time_s"] == pytest.approx(tau * math.log(9), abs=1e-3)
    assert m["settling_time_s"] == pytest.approx(tau * math.log(20), abs=1e-3)
    assert m["overshoot_kPa"] == 0.0
    assert m["iae_kPa_s"] == pytest.approx(20.0 * tau * (1 - math.exp(-4.0 / tau)), rel=1e-3)
    assert len(m["steps"]) == 1 and m["steps"][0]["to_kPa"] == 170.0


def test_step_metrics_of_a_second_order_overshoot():
    # underdamped ζ = 0.5: overshoot = Δ·exp(-πζ/√(1-ζ²)) = 16.3 % of the step
    from scipy import signal
    zeta, wn = 0.5, 8.0
    t = np.arange(0.0, 4.0, 0.001)
    _, s = signal.step(([wn ** 2], [1.0, 2 * zeta * wn, wn ** 2]), T=t)
    r = np.where(t < 0.5, 150.0, 160.0)
    y = 150.0 + 10.0 * np.interp(t - 0.5, t, s, left=0.0)
    m = step_response_metrics(t, r, y)
    assert m["overshoot_kPa"] == pytest.approx(10.0 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta ** 2)), abs=0.01)


def test_open_loop_scenarios_are_refused(tmp_path):
    path = tmp_path / "open.toml"
    path.write_text('duration = 1.0\nmode = "open_loop"\n[[segment]]\nt = 0.0\nN = 3000.0\nwg_dc = 20.0\n')
    with pytest.raises(ScenarioError, match="open.toml.*closed_loop"):
        load_bench_setup(path)


def test_bench_command_reports_bad_scenario_in_one_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("duration = 1.0\n")
    result = subprocess.run([sys.executable, "-m", "ecuboost", "bench", "--scenario", str(bad), "-o",
                             str(tmp_path / "run")], capture_output=True, text=True)
    assert result.returncode == 2
    assert "bad.toml" in result.stderr and "Traceback" not in result.stderr


def test_bench_refuses_udp_multicast(tmp_path):
    result = subprocess.run([sys.executable, "-m", "ecuboost", "bench", "--scenario",
                             str(scenario_path("bench_short")), "--interface", "udp_multicast", "-o",
                             str(tmp_path / "run")], capture_output=True, text=True)
    assert result.returncode == 2 and "udp_multicast" in result.stderr


def test_peer_processes_run_the_hil_entry_point_with_specs_it_reads_back(tmp_path):
    from ecuboost.hil.bench import _peer_command
    from ecuboost.hil.peerspec import BusEnd, from_json

    cal = tmp_path / "cal.toml"
    cal.write_text(default_calibration_path().read_text())
    setup = load_bench_setup(scenario_path("bench_short"), cal_path=str(cal), model_path="model.toml")
    bus = BusEnd("socketcan", "vcan0", stats_path="stats.json")
    specs = {}
    for name in ("plant", "ecu"):
        argv = _peer_command(name, setup, load_calibration(setup.cal_path), bus)
        assert argv[1:4] == ["-m", "ecuboost.hil.peerprocess", name] and len(argv) == 5
        specs[name] = from_json(name, argv[4])
        assert specs[name].bus == bus
    assert specs["ecu"].cal_path == str(cal)
    plant = specs["plant"]
    assert (plant.conditions, plant.model_path, plant.scenario_path) == (setup.conditions, "model.toml", None)
    assert (plant.N_rpm, plant.throttle_pct) == (setup.profile(0.0)["N"], setup.profile(0.0)["throttle"])
