"""The plant's position dynamics per direction and with a slow mode (actuator.dynamics_close_ratio, slow_share, slow_T_s)."""

import numpy as np
import pytest
from scipy import signal

from ecuboost.errors import ModelParameterError
from ecuboost.numeric.actuator import position_from_pressure
from ecuboost.plant import load_plant_parameters
from ecuboost.plant.engine import actuator_step, new_state
from ecuboost.plant.layout import S_K, S_P0

DT_S = 0.001


def actuator_run(overrides, duties_pct, hold_s, N_rpm=4000.0):
    """(static position %, position %) per 1 ms step of the plant's actuator held at each duty for hold_s (s)."""
    params = load_plant_parameters().with_overrides(overrides, "test")
    state = new_state(params, DT_S, 101.3, 298.0)
    static, pos = [], []
    for duty in duties_pct:
        for _ in range(int(round(hold_s / DT_S))):
            p_wg, x = actuator_step(params.array, state, duty, N_rpm, 180.0, 100.0)
            static.append(position_from_pressure(p_wg, state[S_K], state[S_P0]))
            pos.append(x)
    return np.array(static), np.array(pos)


def reference(static, T_s, beta, share=0.0, slow_T_s=1.0):
    """eq 2.6 (and the slow first-order mode) driven by ``static`` through scipy's zero-order-hold discretisation, one
    step ahead as the plant reports the state after its step."""
    def run(num, den):
        d = signal.cont2discrete(signal.tf2ss(num, den), DT_S, method="zoh")
        _, y, _ = signal.dlsim(d[:4] + (DT_S,), static, x0=None)
        return y.ravel()
    fast = run([beta * T_s, 1.0], [T_s * T_s, 2.0 * T_s, 1.0])
    return (1.0 - share) * fast + share * run([1.0], [slow_T_s, 1.0])


@pytest.mark.parametrize("ratio, share", [(3.0, 0.0), (0.4, 0.0), (1.0, 0.3), (2.5, 0.25)])
def test_closing_takes_its_own_time_constant_and_the_slow_mode_its_share(ratio, share):
    T, beta, slow_T = 0.15, 2.8, 1.2  # the shipped dynamics at 4000 rpm
    knobs = {"actuator.dynamics_close_ratio": ratio, "actuator.slow_share": share, "actuator.slow_T_s": slow_T}
    hold = 8.0  # both modes settle before the closing step
    static, pos = actuator_run(knobs, [20.0, 60.0], hold)  # opening from rest, then closing (the duty lowers p_wg)
    k = int(hold / DT_S)
    assert static[k + 200] < static[k - 1] - 10.0
    # from rest the position opens all along: the opening dynamics on the static position
    np.testing.assert_allclose(pos[: k - 1], np.clip(reference(static[:k], T, beta, share, slow_T)[1:], 0, 100),
                               atol=1e-6)
    # from the settled state it closes all along: the closing time constant on the static position's change
    down = static[k - 1] + reference(static[k - 1:] - static[k - 1], T * ratio, beta, share, slow_T)
    np.testing.assert_allclose(pos[k - 1:-1], np.clip(down[1:], 0, 100), atol=0.02)


def test_a_slow_share_of_one_or_more_is_refused():
    with pytest.raises(ModelParameterError, match="slow_share"):
        load_plant_parameters().with_overrides({"actuator.slow_share": 1.0}, "test")
