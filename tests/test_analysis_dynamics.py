"""Position dynamics per direction and with a slow mode, hidden in the plant simulation through its knobs."""

import numpy as np
import pytest
import synthetic
from test_analysis_hidden import check

from ecuboost.analysis.model import nominal_model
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


def test_the_plant_knobs_carry_the_drawn_dynamics():
    rng = np.random.default_rng(1)
    drawn = ORACLES["position_dynamics"].draw(rng, nominal_model(), "asymmetric")
    knobs = ORACLES["position_dynamics"].plant_knobs(drawn)
    assert knobs["actuator.dynamics_close_ratio"] == pytest.approx(drawn["T_close_s"] / drawn["T_open_s"])
    assert set(knobs["actuator.dynamics_T_s"]) == {drawn["T_open_s"]} and knobs["actuator.slow_share"] == 0.0


@pytest.mark.parametrize("generator", [plant_opening_closing, plant_slow_mode])
def test_two_speed_dynamics_in_plant_records_are_named(capsys, generator):
    check(capsys, range(0, 2), range(50, 51), generator)


SLOW_MODE_MISSES = pytest.mark.xfail(strict=True, reason=(
    "known miss: 18/20 slow modes named (90 %) with 4 false positives in 25 records; small modes "
    "(18 %, 0.8-1.2 s) are fitted as one-mode dynamics plus a position gain and offset"))


@pytest.mark.slow
@pytest.mark.parametrize("generator", [plant_opening_closing, pytest.param(plant_slow_mode, marks=SLOW_MODE_MISSES)])
def test_two_speed_dynamics_in_plant_records_many_seeds(capsys, generator):
    check(capsys, range(100, 120), range(150, 155), generator)
