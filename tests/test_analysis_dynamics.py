"""Position dynamics per direction and with a slow mode (both ways or one way only), hidden in the plant simulation
through its knobs."""

import numpy as np
import pytest
import sweeps
import synthetic
from test_analysis_hidden import check, check_seed
from test_plant_position_modes import DT_S, actuator_run, reference

from ecuboost.analysis import extend, loading, report, submodels, validation
from ecuboost.analysis.effects.position import PositionDynamics
from ecuboost.analysis.model import nominal_model
from ecuboost.errors import ModelParameterError
from ecuboost.plant import load_plant_parameters
from ecuboost.sim.schedule import Schedule
from ecuboost.sim.simulate import simulate_open_loop
from oracles import ORACLES

LENGTH_S = 60.0


def plant_dynamics(seed, kind, n_effects=None):
    """A LENGTH_S plant record with position dynamics of ``kind`` (asymmetric, slow_mode) hidden, none if n_effects == 0."""
    rng = np.random.default_rng(seed + 80_000)
    effects = {} if n_effects == 0 else {"position_dynamics": ORACLES["position_dynamics"].draw(rng, nominal_model(),
                                                                                              kind)}
    return synthetic.generate_plant(seed, effects=effects, duration_s=LENGTH_S)


def plant_opening_closing(seed, n_effects=None):
    """Plant record whose wastegate closes 2-3.5 times slower or faster than it opens."""
    return plant_dynamics(seed, "asymmetric", n_effects)


def plant_slow_mode(seed, n_effects=None):
    """Plant record whose position follows a slow mode with 15-35 % of it (0.8-3 s)."""
    return plant_dynamics(seed, "slow_mode", n_effects)


def closing_creep(rng):
    """Hidden dynamics of a wastegate that creeps only while closing: nominal fast dynamics, 15-35 % of the position
    following a closing-only mode of 0.8-3 s (opening follows the fast dynamics alone)."""
    drawn = ORACLES["position_dynamics"].draw(rng, nominal_model(), "slow_mode")
    return dict(drawn, slow_direction="closing")


def plant_closing_creep(seed, n_effects=None):
    """Plant record whose wastegate creeps on closing only (closing_creep), none if n_effects == 0."""
    rng = np.random.default_rng(seed + 80_000)
    effects = {} if n_effects == 0 else {"position_dynamics": closing_creep(rng)}
    return synthetic.generate_plant(seed, effects=effects, duration_s=LENGTH_S)


LAB_COLUMNS = ("t", "N", "wg_dc", "wg_pos", "w_tc", "p_im", "m_air")
"""What a lab wastegate record logs: PWM, position, shaft speed, p_im, air mass flow (no p_wg, p_ac, p_bc, p_ic,
throttle nor ambient)."""
SUPPLY_COLUMNS = ("p_ac", "p_bc", "p_amb")
"""The supply of the solenoid, where a lab logs it."""


def lab_record(seed, overrides, columns=LAB_COLUMNS):
    """12.5 s at 80 Hz of part load with the duty stepping every 2.5 s between 0 % (wastegate open) and 30-55 %, from
    the plant with ``overrides``: a LiU course-engine record's columns."""
    rng = np.random.default_rng(seed)
    params = load_plant_parameters().with_overrides(overrides, "hidden")
    N, throttle = float(rng.uniform(3200.0, 3800.0)), float(rng.uniform(60.0, 80.0))
    duties = np.where(np.arange(5) % 2 == 0, 0.0, rng.uniform(30.0, 55.0, 5))
    values = np.array([[N, throttle, d, np.nan] for d in duties])
    cols = simulate_open_loop(params, Schedule(np.arange(5) * 2.5, values, np.zeros(5)), 12.5, sample_rate_Hz=80.0,
                              noise={"wg_pos": 0.3}, seed=seed)
    return {name: cols[name] for name in columns}


def test_the_plant_knobs_carry_the_drawn_dynamics():
    rng = np.random.default_rng(1)
    drawn = ORACLES["position_dynamics"].draw(rng, nominal_model(), "asymmetric")
    knobs = ORACLES["position_dynamics"].plant_knobs(drawn)
    assert knobs["actuator.dynamics_close_ratio"] == pytest.approx(drawn["T_close_s"] / drawn["T_open_s"])
    assert set(knobs["actuator.dynamics_T_s"]) == {drawn["T_open_s"]} and knobs["actuator.slow_share"] == 0.0


@pytest.mark.parametrize("way", ["closing", "opening"])
def test_a_one_way_slow_mode_leaves_the_other_way_to_the_fast_first_lag(way):
    T, beta, share, slow_T = 0.15, 2.8, 0.3, 1.2  # the shipped fast dynamics at 4000 rpm
    knobs = {"actuator.slow_share": share, "actuator.slow_T_s": slow_T, "actuator.slow_direction": way}
    hold = 8.0  # both modes settle before the closing step
    static, pos = actuator_run(knobs, [20.0, 60.0], hold)  # opening from rest, then closing (the duty lowers p_wg)
    k = int(hold / DT_S)
    opening_T, closing_T = (T, slow_T) if way == "closing" else (slow_T, T)
    np.testing.assert_allclose(pos[: k - 1], np.clip(reference(static[:k], T, beta, share, opening_T)[1:], 0, 100),
                               atol=1e-6)
    down = static[k - 1] + reference(static[k - 1:] - static[k - 1], T, beta, share, closing_T)
    np.testing.assert_allclose(pos[k - 1:-1], np.clip(down[1:], 0, 100), atol=0.02)


def test_a_lab_record_of_duty_position_and_p_im_gets_its_actuator_path_checked():
    data = loading.prepare(lab_record(4, {}), "lab record")
    rep = report.build_report(extend.analyse(data), data)
    info = rep["coverage"]["duty_position"]
    assert info["checked"] and info["estimated"]["p_ac"] == submodels.FREE_SUPPLY_FROM_P_IM
    (n,) = [n for n in rep["nominal_errors"] if n["path"] == "duty_position"]
    assert n["rms"] < 0.4  # the position's noise is 0.3 %
    assert not [e for e in rep["effects"] if e["supported"] and e["signal"] == "wg_pos"]


@pytest.mark.slow  # a minute or more: every candidate is tried on each of the step folds
def test_a_closing_creep_in_a_lab_record_is_named_with_its_time_constant():
    truth = {"T_open_s": 0.12, "T_close_s": 0.12, "beta": 1.8, "slow_share": 0.25, "slow_T_s": 1.0,
             "slow_direction": "closing"}
    record = lab_record(4, ORACLES["position_dynamics"].plant_knobs(truth), LAB_COLUMNS + SUPPLY_COLUMNS)
    data = loading.prepare(record, "lab record")
    rep = report.build_report(extend.analyse(data), data)
    assert rep["coverage"]["duty_position"]["checked"]
    (found,) = [e for e in rep["effects"] if e["supported"] and e["name"] == "position_dynamics"]
    p = found["parameters"]
    assert p["slow_direction"] == "closing" and p["slow_T_s"] == pytest.approx(1.0, rel=0.25)
    assert ORACLES["position_dynamics"].matches(truth, p, data.fs_hz)
    assert p["slow_mode"].startswith("slow closing mode, share 0.2")


def lab_closing_creep(seed, n_effects=None):
    """(lab_record columns, truth): nominal fast dynamics with 20-40 % of the position creeping on closing only with
    0.6-1.5 s (the LiU records' slow closing mode), none if n_effects == 0; only LAB_COLUMNS are logged."""
    rng = np.random.default_rng(seed + 90_000)
    nominal = nominal_model()
    T, beta = float(np.median(nominal.dyn_T)), float(np.median(nominal.dyn_beta))
    truth = {"T_open_s": T, "T_close_s": T, "beta": beta, "slow_share": rng.uniform(0.2, 0.4),
             "slow_T_s": rng.uniform(0.6, 1.5), "slow_direction": "closing"}
    effects = {} if n_effects == 0 else {"position_dynamics": truth}
    knobs = ORACLES["position_dynamics"].plant_knobs(truth) if effects else {}
    return lab_record(seed, knobs), effects


def test_a_closing_creep_on_duty_position_and_p_im_alone_is_estimated_with_its_time_constant():
    truth = {"T_open_s": 0.12, "T_close_s": 0.12, "beta": 1.8, "slow_share": 0.25, "slow_T_s": 1.0,
             "slow_direction": "closing"}
    data = loading.prepare(lab_record(4, ORACLES["position_dynamics"].plant_knobs(truth)), "lab record")
    subs, _, _ = submodels.build(data, validation.choose(data))
    sub = subs["duty_position"]
    sub.nominal = sub.fit_free(nominal_model())  # u_max and supply_scale fitted without a slow mode take up some of it
    p = PositionDynamics().estimate(sub, sub.nominal).parameters
    assert p["slow_direction"] == "closing" and p["slow_T_s"] == pytest.approx(1.0, rel=0.25)
    assert p["slow_share"] == pytest.approx(0.25, abs=0.05)
    assert ORACLES["position_dynamics"].matches(truth, p, data.fs_hz)


@pytest.mark.statistical  # a minute per record: every candidate is tried on each of the step folds
@sweeps.seeds(range(10, 12), range(20, 21))
def test_a_closing_creep_in_duty_position_lab_records_many_seeds(sweep, seed, n_effects):
    check_seed(sweep, seed, n_effects, lab_closing_creep)


@pytest.mark.parametrize("generator", [plant_opening_closing, plant_slow_mode, plant_closing_creep])
def test_two_speed_dynamics_in_plant_records_are_named(capsys, generator):
    check(capsys, range(0, 2), range(50, 51), generator)


@pytest.mark.slow
@pytest.mark.parametrize("generator", [plant_opening_closing, plant_slow_mode, plant_closing_creep])
@sweeps.seeds(range(100, 120), range(150, 155))
def test_two_speed_dynamics_in_plant_records_many_seeds(sweep, generator, seed, n_effects):
    check_seed(sweep, seed, n_effects, generator)


def test_an_unknown_slow_direction_is_refused():
    with pytest.raises(ModelParameterError, match="actuator.slow_direction"):
        load_plant_parameters().with_overrides({"actuator.slow_direction": "sideways"}, "model file")
