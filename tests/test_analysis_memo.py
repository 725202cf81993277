"""The memo of whole-record evaluations: reused only for the same arrays and parameters, never stale."""

import numpy as np
import pytest
import synthetic

from ecuboost.analysis import loading, sensing, submodels, validation
from ecuboost.analysis.memo import Memo
from ecuboost.analysis.model import Drift, actuator_overrides, nominal_model
from ecuboost.errors import SimulationDiverged


def test_memo_keys_on_identity_and_scalars_and_keeps_the_latest():
    memo, calls = Memo(2), []

    def square(x):
        calls.append(1)
        return x * x

    a, b = np.arange(3.0), np.arange(3.0)
    first = memo.get(lambda: square(a), (a,), 1.0)
    assert memo.get(lambda: square(a), (a,), 1.0) is first and len(calls) == 1
    memo.get(lambda: square(b), (b,), 1.0)  # equal values, another array: evaluated
    memo.get(lambda: square(a), (a,), 2.0)  # another scalar: evaluated, the first entry dropped (size 2)
    assert len(calls) == 3
    memo.get(lambda: square(a), (a,), 1.0)
    assert len(calls) == 4
    with pytest.raises(ValueError):
        first[0] = 1.0  # every caller shares the result: read-only


def test_memo_leaves_an_input_returned_as_it_is_writable():
    a = np.arange(3.0)
    assert Memo(2).get(lambda: a, (a,), 0) is a and a.flags.writeable


def record(n=4000, fs_hz=80.0, seed=1):
    """Columns of a random actuator record (duty steps, feeding pressures, speed, slow temperature)."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / fs_hz
    return {"t": t, "wg_dc": np.repeat(rng.uniform(0.0, 100.0, n // 40), 40),
            "p_ac": 180.0 + rng.normal(0.0, 2.0, n), "p_bc": np.full(n, 100.0),
            "N": np.repeat(rng.uniform(2000.0, 5500.0, n // 400), 400), "T_amb": np.linspace(290.0, 300.0, n)}


def fresh(evaluate, *args):
    """``evaluate(*args)`` with every memo of the submodels emptied first."""
    for memo in (sensing.FEEDING_PRESSURES, sensing.SUPPLIES, submodels.MAP_PRESSURES,
                 submodels.DELAYED_PRESSURES, submodels.STATIC_POSITIONS, submodels.POSITIONS, submodels.TABLES):
        memo.clear()
    return evaluate(*args)


def test_actuator_series_after_each_parameter_change_equal_a_fresh_evaluation():
    cols = record()
    nominal = nominal_model()
    models = [nominal, nominal.replace(delay_s=0.21), nominal.replace(u_max=80.0), nominal.replace(delay_s=0.0),
              nominal.replace(hysteresis_pct=6.0), nominal.replace(shape="linear", u_min=5.0, u_max=95.0),
              nominal.replace(dp0_kPa=4.0), nominal.replace(gain_ratio=1.3), nominal.with_dynamics(0.2, 1.5),
              nominal.with_dynamics(0.2, 1.5).replace(close_ratio=2.0),
              nominal.replace(slow_share=0.2, slow_T_s=2.0),
              nominal.replace(drift=Drift("p0", "T_amb", 295.0, 0.8)),
              nominal.replace(drift=Drift("k", "T_amb", 295.0, 0.01)), nominal]
    for model in models:
        p = submodels.actuator_pressure(model, cols)
        np.testing.assert_array_equal(p, fresh(submodels.actuator_pressure, model, cols))
        x = submodels.actuator_position(model, cols, p, 80.0)
        np.testing.assert_array_equal(x, fresh(submodels.actuator_position, model, cols, p, 80.0))


def test_a_new_record_is_evaluated_anew():
    nominal = nominal_model()
    one, other = record(seed=1), record(seed=2)
    p_one = submodels.actuator_pressure(nominal, one)
    p_other = submodels.actuator_pressure(nominal, other)
    assert not np.array_equal(p_one, p_other)
    np.testing.assert_array_equal(p_other, fresh(submodels.actuator_pressure, nominal, other))


def plant_path():
    """The boost submodel of a 12 s plant record."""
    cols, _ = synthetic.generate_plant(7, n_effects=0, duration_s=12.0, fs_hz=40.0)
    data = loading.prepare(cols, "plant record")
    subs, _, _ = submodels.build(data, validation.choose(data))
    return subs["boost"]


def test_a_simulation_started_in_a_second_thread_is_the_one_simulate_returns():
    boost, model = plant_path(), nominal_model().replace(delay_s=0.2)
    direct = boost.run_plant(actuator_overrides(model), ramped=True)
    boost.prefetch(model)
    out = boost.simulate(model)
    assert out.keys() == direct.keys()
    for name in direct:
        np.testing.assert_array_equal(out[name], direct[name])
    assert boost.simulate(model) is out  # kept, not simulated again


def test_an_error_in_the_second_thread_reaches_the_caller_of_simulate():
    boost = plant_path()

    def diverge(overrides, ramped, parts=None):
        raise SimulationDiverged("plant: p_ic not finite at 3 s")

    boost.run_plant = diverge
    boost.prefetch(nominal_model())
    with pytest.raises(SimulationDiverged, match="not finite at 3 s"):
        boost.simulate(nominal_model())
