"""--learned and --cal-out on sim, replay, ecu and bench: the table persists across runs, folds into the map, bad input is one line."""

from importlib import resources

import numpy as np
import pytest

from ecuboost.calibration import load_calibration, write_calibration
from ecuboost.cli import main
from ecuboost.controller import read_learned, write_learned, zero_table
from ecuboost.measured import read_measured, write_measured

from calibrations import CONTROLLER_CAL_PATH, controller_calibration

SCENARIOS = resources.files("ecuboost") / "data" / "scenarios"


@pytest.fixture
def adapting(tmp_path):
    """A calibration file with adaptation on (the test fixture, band 3 kPa, quick learning), and it loaded."""
    cal = controller_calibration().updated({"feedforward_adaptation": {"enabled": True, "rate_per_s": 1.0}})
    path = write_calibration(cal, tmp_path / "adapt.toml")
    return path, load_calibration(path)


def ramp_log(path, n=600, Ts=0.01):
    """Write tick-spaced inputs: reference 150 kPa at 3000 rpm, boost settling 2 kPa below, then on target."""
    t = np.arange(n) * Ts
    y = 150.0 - 2.0 * np.exp(-t / 2.0)
    write_measured(path, {"t": t, "p_ref": np.full(n, 150.0), "p_ic": y, "N": np.full(n, 3000.0)})
    return path


def test_replay_round_trip_continues_from_the_saved_table(tmp_path, adapting):
    cal_path, cal = adapting
    log, nvm, out = ramp_log(tmp_path / "in.csv"), tmp_path / "nvm.toml", tmp_path / "out.csv"
    args = ["replay", str(log), "--cal", str(cal_path), "-o", str(out), "--learned", str(nvm)]
    assert main(args) == 0 and nvm.exists()
    first = read_learned(nvm, cal)
    end_of_first = read_measured(out)["ff_learn"][-1]
    assert first.any() and end_of_first > 0.0
    assert main(args + ["--cal-out", str(tmp_path / "folded.toml")]) == 0
    # the second run starts from the first one's table: its first tick sees the learned correction (plus the
    # first tick's own transfer, Ki*Ts*e*rate*Ts = 0.5*0.01*2*1*0.01 = 1e-4 %)
    assert read_measured(out)["ff_learn"][0] == pytest.approx(end_of_first + 1e-4, abs=2e-5)
    second = read_learned(nvm, cal)
    assert np.all(np.abs(second) >= np.abs(first)) and second.max() > first.max()
    folded = load_calibration(tmp_path / "folded.toml")
    assert np.allclose(np.array(folded.ff_duty), np.clip(np.array(cal.ff_duty) + second, cal.u_lo, cal.u_hi))


def test_sim_writes_the_table_and_starts_from_it(tmp_path, adapting):
    cal_path, cal = adapting
    nvm, out = tmp_path / "nvm.toml", tmp_path / "sim.csv"
    saved = zero_table(cal)
    saved[2, 1:3] = 1.5       # 3500 rpm row, p_ref 130 and 160 kPa
    write_learned(nvm, cal, saved)
    scenario = str(SCENARIOS / "ref_steps.toml")
    assert main(["sim", "--scenario", scenario, "--cal", str(cal_path), "-o", str(out), "--learned", str(nvm)]) == 0
    final = read_learned(nvm, cal)
    assert not np.array_equal(final, saved)
    assert np.array_equal(final[[0, 1, 3, 4]], saved[[0, 1, 3, 4]])   # only the 3500 rpm row is visited
    assert "ff_learn" in read_measured(out)


def test_bench_embedded_ecu_keeps_its_table_and_sends_it(tmp_path, adapting):
    cal_path, cal = adapting
    nvm = tmp_path / "nvm.toml"
    args = ["bench", "--scenario", str(SCENARIOS / "bench_short.toml"), "--cal", str(cal_path),
            "-o", str(tmp_path / "run"), "--learned", str(nvm), "--cal-out", str(tmp_path / "cal_out.toml")]
    assert main(args) == 0
    table = read_learned(nvm, cal)
    assert table.any()
    run = read_measured(tmp_path / "run" / "run.csv")
    # EcuTerms carries the learned correction at the operating point (0.025 % steps on the bus)
    assert np.nanmax(np.abs(run["ff_learn"])) > 0.0
    assert np.nanmax(np.abs(run["ff_learn"])) <= np.abs(table).max() + 0.025
    assert load_calibration(tmp_path / "cal_out.toml").ff_duty != cal.ff_duty


def test_ecu_peer_writes_its_table_when_it_stops(tmp_path, adapting, capsys):
    cal_path, cal = adapting
    nvm = tmp_path / "nvm.toml"
    saved = zero_table(cal)
    saved[0, 0] = -2.0
    write_learned(nvm, cal, saved)
    assert main(["ecu", "--interface", "virtual", "--channel", f"learned-{tmp_path.name}", "--duration", "0.3",
                 "--cal", str(cal_path), "--learned", str(nvm)]) == 0
    assert np.array_equal(read_learned(nvm, cal), saved)   # no sensors on the bus: fail-safe, nothing learned
    assert "learned feedforward correction" in capsys.readouterr().out


@pytest.mark.parametrize(("content", "words"), [
    ('format = "ecuboost learned feedforward correction"\nversion = 1\n', "p_ref: missing key"),
    ("not toml [", "not valid TOML"),
])
def test_a_bad_learned_file_is_one_line_and_exit_2(tmp_path, adapting, capsys, content, words):
    cal_path, _ = adapting
    bad = tmp_path / "bad.toml"
    bad.write_text(content)
    out = tmp_path / "out.csv"
    assert main(["replay", str(ramp_log(tmp_path / "in.csv")), "--cal", str(cal_path), "-o", str(out),
                 "--learned", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{bad}: " in err and words in err
    assert not out.exists()


def test_a_table_for_another_map_is_refused(tmp_path, adapting, capsys):
    cal_path, cal = adapting
    other = cal.updated({"feedforward": {"p_ref": [100.0, 130.0, 160.0, 190.0, 230.0]}})
    nvm = write_learned(tmp_path / "nvm.toml", other, zero_table(other))
    assert main(["replay", str(ramp_log(tmp_path / "in.csv")), "--cal", str(cal_path), "-o", str(tmp_path / "o.csv"),
                 "--learned", str(nvm)]) == 2
    assert "nvm.toml: p_ref: is not the calibration's feedforward.p_ref" in capsys.readouterr().err


@pytest.mark.parametrize("command", ["replay", "sim-open-loop"])
def test_without_adaptation_or_controller_the_options_are_refused(tmp_path, capsys, command):
    nvm = tmp_path / "nvm.toml"
    if command == "replay":
        args = ["replay", str(ramp_log(tmp_path / "in.csv")), "--cal", str(CONTROLLER_CAL_PATH), "-o",
                str(tmp_path / "o.csv"), "--learned", str(nvm)]                # the fixture does not adapt
        words = "feedforward_adaptation.enabled: must be true"
    else:
        args = ["sim", "--scenario", str(SCENARIOS / "duty_steps.toml"), "-o", str(tmp_path / "o.csv"),
                "--cal-out", str(tmp_path / "c.toml")]
        words = "mode open_loop runs no controller"
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and words in err and not nvm.exists()


def test_the_process_bench_hands_the_table_to_its_ecu_and_starts_the_plant_at_the_learned_duty(tmp_path, adapting):
    from ecuboost.hil.bench import _peer_command, start_duty
    from ecuboost.hil.peerspec import BusEnd, from_json
    from ecuboost.hil.scenario import load_bench_setup

    cal_path, cal = adapting
    setup = load_bench_setup(str(SCENARIOS / "bench_short.toml"), str(cal_path))
    table = zero_table(cal) + 1.25
    nvm = write_learned(tmp_path / "ecu_learned.toml", cal, table)
    bus = BusEnd("socketcan", "vcan0", stats_path=str(tmp_path / "s.json"))
    ecu = from_json("ecu", _peer_command("ecu", setup, cal, bus, learned_path=nvm)[-1])
    assert ecu.learned_path == str(nvm)
    plant = from_json("plant", _peer_command("plant", setup, cal, bus, learned_path=nvm)[-1])
    start = setup.profile(0.0)
    assert plant.duty_pct == pytest.approx(start_duty(cal, start) + 1.25, rel=1e-12)


def test_a_bad_adaptation_key_in_the_calibration_is_one_line(tmp_path, capsys):
    text = (tmp_path / "c.toml")
    write_calibration(controller_calibration(), text)
    text.write_text(text.read_text() + "\n[feedforward_adaptation]\nenabled = true\nrate_per_s = 250.0\n")
    assert main(["replay", str(ramp_log(tmp_path / "in.csv")), "--cal", str(text), "-o", str(tmp_path / "o.csv")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "c.toml: feedforward_adaptation.rate_per_s: must be <= 1/Ts (100.0)" in err
