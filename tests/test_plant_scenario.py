"""Tests of scenario files, the simulation on them and the ``ecuboost sim`` command."""

from importlib import resources

import numpy as np
import pytest

from ecuboost.cli import main
from ecuboost.errors import ScenarioError
from ecuboost.measured import read_measured
from ecuboost.plant import load_plant_parameters
from ecuboost.sim import Schedule, load_scenario, simulate_open_loop, simulate_scenario

from calibrations import controller_calibration

SCENARIOS = resources.files("ecuboost") / "data" / "scenarios"
SCHEMA = ("t", "N", "wg_dc", "p_ic", "p_amb", "T_amb", "m_air", "throttle", "p_wg", "wg_pos", "p_ac", "p_bc", "p_im",
          "w_tc")
OPEN = """duration = 3.0
sample_rate = 100.0
mode = "open_loop"
warmup = 2.0
{extra}
[[segment]]
t = 0.0
N = 3000.0
wg_dc = 20.0
{segments}"""
BARE = OPEN.format(extra="", segments="")


def write(tmp_path, text):
    """Write a scenario file and return its path."""
    path = tmp_path / "scen.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("name", ["duty_steps", "duty_steps_2500", "duty_ramp", "ref_steps"])
def test_shipped_scenarios_load(name):
    scen = load_scenario(SCENARIOS / f"{name}.toml")
    assert scen.duration_s > 0 and scen.sample_rate_Hz == 80.0
    assert scen.schedule.t[0] == 0.0


def test_ramp_interpolates_from_the_previous_segment_and_steps_hold(tmp_path):
    path = write(tmp_path, OPEN.format(extra="", segments="[[segment]]\nt = 1.0\nwg_dc = 60.0\nramp = true\n"
                                                         "[[segment]]\nt = 2.0\nN = 3500.0\n"))
    cols = simulate_scenario(load_scenario(path), load_plant_parameters())
    t = cols["t"]
    assert len(t) == 301 and t[-1] == pytest.approx(3.0)
    np.testing.assert_allclose(cols["wg_dc"], np.interp(t, [0.0, 1.0], [20.0, 60.0]), atol=0.41)
    np.testing.assert_array_equal(cols["N"], np.where(t < 2.0 - 1e-9, 3000.0, 3500.0))
    np.testing.assert_array_equal(cols["throttle"], 100.0)
    assert "p_ref" not in cols


def test_noise_is_seeded_and_has_the_given_spread(tmp_path):
    text = OPEN.format(extra="seed = 7\n[sensors]\nnoise = { p_ic = 0.5 }\n", segments="")
    a = simulate_scenario(load_scenario(write(tmp_path, text)), load_plant_parameters())
    b = simulate_scenario(load_scenario(write(tmp_path, text)), load_plant_parameters())
    c = simulate_scenario(load_scenario(write(tmp_path, text.replace("seed = 7", "seed = 8"))), load_plant_parameters())
    np.testing.assert_array_equal(a["p_ic"], b["p_ic"])
    assert not np.array_equal(a["p_ic"], c["p_ic"])
    assert np.std(a["p_ic"] - a["p_ic_smooth"]) == pytest.approx(0.5, rel=0.15)
    np.testing.assert_array_equal(a["wg_pos"], c["wg_pos"])


def test_closed_loop_tracks_the_reference_and_holds_duty_between_ticks(tmp_path):
    cal = controller_calibration().updated({"pid": {"Kp": 0.2, "Ki": 0.6, "Kd": 0.03},
                                      "feedforward": {"duty": [[0.0] * 5] * 5}})
    path = write(tmp_path, 'duration = 10.0\nsample_rate = 1000.0\nmode = "closed_loop"\nwarmup = 10.0\n'
                           '[[segment]]\nt = 0.0\nN = 3500.0\np_ref = 150.0\n[[segment]]\nt = 1.0\np_ref = 170.0\n')
    cols = simulate_scenario(load_scenario(path), load_plant_parameters(), cal)
    t, y = cols["t"], cols["p_ic"]
    assert abs(np.mean(y[(t > 0.5) & (t < 1.0)]) - 150.0) < 0.5
    assert abs(np.mean(y[t > 9.0]) - 170.0) < 0.5
    assert np.max(y) < 180.0
    changes = t[1:][np.diff(cols["wg_dc"]) != 0]
    ticks = changes / cal.Ts
    np.testing.assert_allclose(ticks, np.round(ticks), atol=0.11)    # duty moves only at 10 ms ticks (1 ms rows)
    for name in ("p_ref", "u_ff", "P", "I", "D", "fault"):
        assert name in cols


def test_closed_loop_without_calibration_is_an_error(tmp_path):
    path = write(tmp_path, 'duration = 1.0\nmode = "closed_loop"\n[[segment]]\nt = 0.0\nN = 3000.0\np_ref = 150.0\n')
    with pytest.raises(ScenarioError, match="needs a calibration"):
        simulate_scenario(load_scenario(path), load_plant_parameters())


@pytest.mark.parametrize("text, words", [
    (OPEN.format(extra="speed = 1\n", segments=""), ["unknown key 'speed'"]),
    (OPEN.format(extra="", segments="[[segment]]\nt = 1.0\nduty = 3.0\n"), ["segment 2", "unknown key 'duty'"]),
    (OPEN.format(extra="", segments="[[segment]]\nt = 0.0\nwg_dc = 3.0\n"), ["segment 2", "later than"]),
    (OPEN.format(extra="", segments="[[segment]]\nt = 1.0\nwg_dc = 130.0\n"), ["segment 2", "wg_dc", "[0, 100]"]),
    (OPEN.format(extra="", segments="[[segment]]\nt = 1.0\nN = 'fast'\n"), ["segment 2", "N", "finite number"]),
    (OPEN.format(extra="", segments="[[segment]]\nt = 1.0\nramp = 1\n"), ["segment 2", "ramp"]),
    (OPEN.format(extra="[sensors]\nnoise = { p_x = 1.0 }\n", segments=""), ["noise", "unknown key 'p_x'"]),
    (OPEN.format(extra="[sensors]\nblur = 1.0\n", segments=""), ["[sensors]", "unknown key 'blur'"]),
    (OPEN.format(extra="seed = -1\n", segments=""), ["seed"]),
    (BARE.replace('"open_loop"', '"open"'), ["mode", "open_loop"]),
    (BARE.replace("duration = 3.0", "duration = 0.0"), ["duration", "(0, "]),
    (BARE.replace("t = 0.0", "t = 0.5"), ["segment 1", "t = 0"]),
    (BARE.replace("wg_dc = 20.0", ""), ["segment 1", "wg_dc not given"]),
    (BARE.replace('"open_loop"', '"closed_loop"'), ["segment 1", "p_ref not given"]),
    ('duration = 1.0\nmode = "open_loop"\n', ["[[segment]]"]),
    ("duration = [", ["not valid TOML"]),
])
def test_bad_scenarios_name_file_segment_and_key(tmp_path, text, words):
    path = write(tmp_path, text)
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    assert str(path) in str(err.value)
    for word in words:
        assert word in str(err.value)


def test_sim_command_writes_the_schema_in_both_modes(tmp_path, capsys):
    for name, extra in (("duty_steps", ()), ("ref_steps", ("--cal", str(resources.files("ecuboost") / "data" /
                                                                           "default_cal.toml")))):
        out, png = tmp_path / f"{name}.csv", tmp_path / f"{name}.png"
        code = main(["sim", "--scenario", str(SCENARIOS / f"{name}.toml"), *extra, "-o", str(out), "--plot", str(png)])
        assert code == 0 and png.stat().st_size > 1000
        data = read_measured(out, required=SCHEMA)
        assert len(data) == 961 and np.all(np.isfinite(data["p_ic"]))
        assert ("p_ref" in data) == (name == "ref_steps")
    assert "simulated 12 s" in capsys.readouterr().out


def test_sim_command_runs_a_model_file_and_reports_bad_input(tmp_path, capsys):
    model = tmp_path / "model.toml"
    model.write_text("[actuator]\ndelay_s = 0.25\ngain_ratio = 0.8\n[sensor]\np_ic_bias_kPa = 2.0\n")
    out = tmp_path / "o.csv"
    assert main(["sim", "--scenario", str(SCENARIOS / "duty_steps.toml"), "--model", str(model), "-o", str(out)]) == 0
    data = read_measured(out, required=SCHEMA)
    np.testing.assert_allclose(data["p_ic"] - data["p_ic_true"], 2.0, atol=1e-6)
    model.write_text("[actuator]\ndelays = 0.25\n")
    assert main(["sim", "--scenario", str(SCENARIOS / "duty_steps.toml"), "--model", str(model), "-o", str(out)]) == 2
    assert "actuator.delays" in capsys.readouterr().err


@pytest.mark.parametrize("schedule, kwargs, words", [
    (Schedule.constant(3000.0, 100.0), {}, ["wg_dc", "nan"]),
    (Schedule.constant(3000.0, 120.0, 40.0), {}, ["throttle", "120"]),
    (Schedule(np.array([0.0, 0.0]), np.full((2, 4), 50.0), np.zeros(2)), {}, ["increase"]),
    (Schedule.constant(3000.0, 100.0, 40.0), {"sample_rate_Hz": 0.0}, ["sample_rate"]),
    (Schedule.constant(3000.0, 100.0, 40.0), {"noise": {"p_x": 1.0}}, ["noise p_x"]),
])
def test_direct_simulation_calls_reject_bad_schedules(schedule, kwargs, words):
    with pytest.raises(ScenarioError) as err:
        simulate_open_loop(load_plant_parameters(), schedule, 1.0, **kwargs)
    for word in words:
        assert word in str(err.value)


def test_sim_command_reports_an_unwritable_output(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    code = main(["sim", "--scenario", str(SCENARIOS / "duty_steps.toml"), "-o", str(blocker / "out.csv")])
    assert code == 2 and "cannot write" in capsys.readouterr().err
