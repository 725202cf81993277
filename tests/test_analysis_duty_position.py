"""The actuator path from duty and position alone (no p_wg, p_ac, p_bc nor p_ic logged): a lab wastegate record."""

import numpy as np
import pytest

from ecuboost.analysis import extend, loading, report, submodels
from ecuboost.cli import main
from ecuboost.measured import write_measured
from ecuboost.plant import load_plant_parameters
from ecuboost.sim.schedule import Schedule
from ecuboost.sim.simulate import simulate_open_loop
from oracles import ORACLES

COLUMNS = ("t", "N", "throttle", "wg_dc", "p_amb", "T_amb", "wg_pos")
"""What a lab wastegate record logs of the actuator: PWM and position, with speed, throttle and ambient."""


def wastegate_steps(seed, overrides=None):
    """8.5 s of part-load duty steps at 50 Hz, one speed and throttle, from the plant (with ``overrides``)."""
    rng = np.random.default_rng(seed)
    params = load_plant_parameters().with_overrides(overrides or {}, "hidden")
    N, throttle = float(rng.uniform(2500.0, 3500.0)), float(rng.uniform(40.0, 70.0))
    duties = rng.choice([10.0, 30.0, 50.0, 70.0, 90.0], 8)
    values = np.array([[N, throttle, d, np.nan] for d in duties])
    cols = simulate_open_loop(params, Schedule(np.arange(8.0), values, np.zeros(8)), 8.5, sample_rate_Hz=50.0,
                              noise={"wg_pos": 0.5}, seed=seed)
    return {name: cols[name] for name in COLUMNS}


def test_duty_and_position_alone_are_checked_through_the_simulated_supply():
    data = loading.prepare(wastegate_steps(1), "lab record")
    analysis = extend.analyse(data)
    rep = report.build_report(analysis, data)
    info = rep["coverage"]["duty_position"]
    assert info["checked"] and info["estimated"]["p_ac"] == submodels.FREE_SUPPLY
    (n,) = [n for n in rep["nominal_errors"] if n["path"] == "duty_position"]
    assert n["free_parameters"]["supply_scale"] == pytest.approx(1.0, abs=0.05)  # the plant is the model's
    assert n["free_parameters"]["u_max"] == pytest.approx(94.5, abs=1.0)
    assert n["rms"] < 0.7  # the position's noise is 0.5 %
    assert not [e for e in rep["effects"] if e["supported"] and e["signal"] == "wg_pos"]


@pytest.mark.slow  # a minute: every candidate is tried on each of the step folds
def test_a_delay_hidden_in_the_plant_is_named_on_the_duty_position_path():
    data = loading.prepare(wastegate_steps(2, {"actuator.delay_s": 0.3}), "lab record")
    found = {f.name: f for f in extend.analyse(data).findings if f.supported and f.signal == "wg_pos"}
    assert set(found) == {"transport_delay"}, {n: f.parameters for n, f in found.items()}
    assert ORACLES["transport_delay"].matches({"delay_s": 0.3}, found["transport_delay"].parameters, 80.0)


def test_the_command_checks_the_path_without_a_hand_given_pressure(tmp_path, capsys):
    path = tmp_path / "lab.csv"
    write_measured(path, wastegate_steps(1))
    assert main(["analyze", str(path)]) == 0
    out = capsys.readouterr().out
    assert "missing p_ac" not in out and "duty_position (wg_pos)" in out
