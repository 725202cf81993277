"""Behaviour of the simulated engine on simulated experiments (thesis 2.4.1, 2.6, 3.2.1) and of the Plant handle."""

import math

import numpy as np
import pytest
from scipy import signal
from scipy.optimize import least_squares

from ecuboost.errors import ScenarioError
from ecuboost.plant import OUTPUT_NAMES, Plant, load_plant_parameters
from ecuboost.sim import Conditions, Schedule, simulate_open_loop

P = load_plant_parameters()
TABLE_N = [2000, 2500, 3000, 3500, 4000, 4500, 5000]
TABLE_K = [0.0866, 0.3079, 0.4598, 0.8032, 0.8829, 0.8273, 0.9380]
TABLE_P0 = [106.8, 106.2, 108.8, 113.4, 112.5, 106.1, 109.7]


def settled(duty, N, params=P, throttle=100.0, seconds=12.0):
    """Outputs of a plant held at duty (%), N (rpm) and throttle (%) until settled."""
    plant = Plant(params)
    plant.advance(seconds, duty, throttle, N)
    return plant.outputs()


def duty_step(N, u0, u1, params=P, dt_s=0.001, after_s=5.0):
    """Time (s, from the step) and p_ic (kPa) of a duty step u0 -> u1 (%) at N (rpm), full throttle."""
    sch = Schedule(np.array([0.0, 1.0]), np.array([[N, 100.0, u0, np.nan], [N, 100.0, u1, np.nan]]), np.zeros(2))
    cols = simulate_open_loop(params, sch, 1.0 + after_s, sample_rate_Hz=200.0,
                              conditions=Conditions(dt_s=dt_s, warmup_s=15.0))
    keep = cols["t"] >= 1.0
    return cols["t"][keep] - 1.0, cols["p_ic"][keep]


def second_order_step(t, K, T, zeta):
    """Unit-step response of K/(T^2 s^2 + 2 T zeta s + 1), eq. 3.2, for any zeta > 0 (closed forms)."""
    if abs(zeta - 1.0) < 1e-6:
        return K * (1 - (1 + t / T) * np.exp(-t / T))
    if zeta < 1.0:
        wd = math.sqrt(1 - zeta**2) / T
        return K * (1 - np.exp(-zeta * t / T) / math.sqrt(1 - zeta**2) * np.sin(wd * t + math.acos(zeta)))
    r = math.sqrt(zeta**2 - 1)
    p1, p2 = (zeta - r) / T, (zeta + r) / T
    return K * (1 - (p2 * np.exp(-p1 * t) - p1 * np.exp(-p2 * t)) / (p2 - p1))


def fit_process_model(t, y, du):
    """Fit eq. 3.2 (K %/kPa, T s, zeta) to a step of du (%) with zero levels before the step (thesis 3.2.1)."""
    dy = (y - y[0]) / du
    res = least_squares(lambda x: second_order_step(t, *x) - dy, [dy[-1], 0.3, 0.8],
                        bounds=([-np.inf, 0.01, 0.05], [np.inf, 5.0, 3.0]))
    return res.x, np.sqrt(np.mean(res.fun**2)) / abs(dy[-1])


@pytest.mark.parametrize("N", [2500, 3500, 5000])
def test_boost_rises_with_duty_from_spring_pressure_to_closed_wastegate(N):
    outs = [settled(u, N) for u in (0, 20, 40, 60, 80, 100)]
    p = [o["p_ic"] for o in outs]
    assert all(b >= a - 0.05 for a, b in zip(p, p[1:]))
    assert p[-1] - p[0] > 10.0
    k, p0 = np.interp(N, TABLE_N, TABLE_K), np.interp(N, TABLE_N, TABLE_P0)
    low, high = outs[0], outs[-1]
    assert low["p_wg"] == pytest.approx(low["p_ac"], abs=0.05)           # duty 0 feeds p_ac (2.4.1)
    assert low["p_wg"] > p0 and low["wg_pos"] == pytest.approx(k * (low["p_wg"] - p0), abs=0.2)
    assert high["p_wg"] == pytest.approx(high["p_bc"], abs=0.05)         # duty 100 feeds p_bc
    assert high["p_wg"] < p0 and high["wg_pos"] == 0.0


def test_boost_levels_are_those_of_a_2_litre_turbo_engine():
    for N in (3500, 4000, 5000):
        assert 110.0 < settled(0, N)["p_ic"] < 150.0
        top = settled(100, N)
        assert 185.0 < top["p_ic"] < 235.0
        assert 0.10 < top["m_air"] < 0.35 and top["w_tc"] < 25000.0
        assert top["p_bc"] < 101.3 < top["p_ic"] < top["p_ac"]


def test_part_throttle_lowers_manifold_pressure_and_air_flow():
    full, part = settled(60, 3000), settled(60, 3000, throttle=15.0)
    assert part["p_im"] < full["p_im"] - 20.0 and part["m_air"] < 0.7 * full["m_air"]
    assert part["p_im"] < part["p_ic"]


def test_steady_actuator_pressure_and_position_follow_eq_2_5_and_2_1():
    N, u = 4000, 35.0
    o = settled(u, N)
    s = (u - 12.5) / 82.0                     # eq. 2.5 with alpha 0.25 is p_bc + (p_ac - p_bc)(1 - s)^2
    assert o["p_wg"] == pytest.approx(o["p_bc"] + (o["p_ac"] - o["p_bc"]) * (1 - s) ** 2, abs=0.02)
    assert o["wg_pos"] == pytest.approx(0.8829 * (o["p_wg"] - 112.5), abs=0.02)


@pytest.mark.parametrize("N, u0, u1", [(2500, 30.0, 50.0), (3000, 30.0, 45.0)])
def test_low_speed_duty_step_is_near_first_order(N, u0, u1):
    t, y = duty_step(N, u0, u1)
    (K, T, zeta), rms = fit_process_model(t, y, u1 - u0)
    assert (y.max() - y[-1]) / (y[-1] - y[0]) < 0.02
    assert zeta >= 0.9 and rms < 0.05 and K > 0
    rise = t[np.argmax(y - y[0] >= 0.9 * (y[-1] - y[0]))] - t[np.argmax(y - y[0] >= 0.1 * (y[-1] - y[0]))]
    assert 0.3 < rise < 2.5


@pytest.mark.parametrize("N", [4500, 5000])
def test_high_speed_duty_step_overshoots(N):
    t, y = duty_step(N, 30.0, 40.0)
    (K, T, zeta), rms = fit_process_model(t, y, 10.0)
    assert (y.max() - y[-1]) / (y[-1] - y[0]) > 0.08
    assert zeta < 0.7 and rms < 0.1 and 0.1 < T < 1.0


def test_step_size_convergence():
    t_ref, y_ref = duty_step(4000, 30.0, 40.0, dt_s=0.00025, after_s=3.0)
    errors = []
    for dt in (0.002, 0.001, 0.0005):
        t, y = duty_step(4000, 30.0, 40.0, dt_s=dt, after_s=3.0)
        errors.append(np.max(np.abs(y - y_ref)))
    assert errors[0] > errors[1] > errors[2]
    assert 1.5 < errors[0] / errors[1] < 3.0                 # first order in the step
    assert errors[1] < 0.1                                   # kPa at the default 1 ms step


def test_plant_step_and_advance_agree_and_keep_time():
    a, b = Plant(P), Plant(P)
    for _ in range(250):
        a.step(40.0, 100.0, 3000.0)
    b.advance(0.25, 40.0, 100.0, 3000.0)
    assert a.t == pytest.approx(0.25) and b.t == pytest.approx(0.25)
    assert a.outputs() == b.outputs()
    assert set(OUTPUT_NAMES[:8]) == {"p_ic", "p_im", "p_ac", "p_bc", "p_wg", "wg_pos", "m_air", "w_tc"}
    assert set(a.outputs()) == set(OUTPUT_NAMES)


@pytest.mark.parametrize("args", [(math.nan, 100.0, 3000.0), (40.0, 101.0, 3000.0), (40.0, 100.0, 0.0),
                                  ("40", 100.0, 3000.0), (-1.0, 100.0, 3000.0)])
def test_bad_plant_inputs_raise_and_leave_the_state_alone(args):
    plant = Plant(P)
    plant.advance(0.1, 40.0, 100.0, 3000.0)
    before = plant.state.copy()
    with pytest.raises(ScenarioError, match="plant input"):
        plant.step(*args)
    np.testing.assert_array_equal(plant.state, before)


def test_delay_knob_moves_the_actuator_response():
    def first_move(delay):
        params = P.with_overrides({"actuator.delay_s": delay})
        plant = Plant(params)
        plant.advance(10.0, 30.0, 100.0, 4000.0)
        p0 = plant.outputs()["p_wg"]
        for k in range(1, 1000):
            plant.step(60.0, 100.0, 4000.0)
            if abs(plant.outputs()["p_wg"] - p0) > 1.0:
                return k * plant.dt_s
        return math.inf

    assert first_move(0.1) == pytest.approx(0.1, abs=0.0015)
    assert first_move(0.3) == pytest.approx(0.3, abs=0.0015)


@pytest.mark.parametrize("step_s, applied_s", [(0.5, 0.5), (0.5003, 0.501), (0.4999, 0.5)])
@pytest.mark.parametrize("rate_Hz", [80.0, 200.0])
def test_recorded_actuator_pressure_follows_the_duty_by_exactly_the_delay(step_s, applied_s, rate_Hz):
    # the plant holds the duty over each 1 ms step, so a step scheduled at step_s acts from applied_s; a row at t
    # logs the duty held at t and p_wg = map(duty held at t - delay): the step first shows on wg_dc at the first row
    # at or after applied_s and on p_wg at the first row at or after applied_s + delay
    sch = Schedule(np.array([0.0, step_s]), np.array([[3000.0, 100.0, 20.0, np.nan], [3000.0, 100.0, 80.0, np.nan]]),
                   np.zeros(2))
    for delay in (0.1, 0.1234):
        cols = simulate_open_loop(P.with_overrides({"actuator.delay_s": delay}), sch, 1.0, sample_rate_Hz=rate_Hz)
        t = cols["t"]
        first_row = lambda at: t[np.flatnonzero(t >= at - 1e-9)[0]]  # noqa: E731
        assert t[np.flatnonzero(cols["wg_dc"] > 50.0)[0]] == pytest.approx(first_row(applied_s))
        moved = np.abs(cols["p_wg"] - cols["p_wg"][0]) > 1.0
        assert t[np.flatnonzero(moved)[0]] == pytest.approx(first_row(applied_s + round(delay, 3)))


def test_gain_ratio_zero_keeps_the_wastegate_shut():
    o = settled(0, 4000, P.with_overrides({"actuator.gain_ratio": 0.0}))
    assert o["wg_pos"] == 0.0
    assert o["p_ic"] == pytest.approx(settled(100, 4000)["p_ic"], abs=0.5)


def test_sensor_bias_and_lag_knobs():
    o = settled(40, 4000, P.with_overrides({"sensor.p_ic_bias_kPa": 3.0}))
    assert o["p_ic"] - o["p_ic_true"] == pytest.approx(3.0, abs=1e-9)
    lagged = Plant(P.with_overrides({"sensor.p_ic_lag_s": 0.2}))
    lagged.advance(10.0, 30.0, 100.0, 4000.0)
    y_prev = lagged.outputs()["p_ic"]
    true, measured = [], []
    for _ in range(1500):
        lagged.step(45.0, 100.0, 4000.0)
        true.append(lagged.outputs()["p_ic_true"])
        measured.append(lagged.outputs()["p_ic"])
    e = math.exp(-0.001 / 0.2)
    expected, _ = signal.lfilter([1 - e], [1, -e], true, zi=[e * y_prev])
    np.testing.assert_allclose(measured, expected, atol=1e-9)
    assert np.max(np.array(true) - np.array(measured)) > 2.0


def test_hysteresis_knob_ignores_small_duty_changes():
    params = P.with_overrides({"actuator.hysteresis_pct": 6.0})
    plant = Plant(params)
    plant.advance(10.0, 40.0, 100.0, 4000.0)
    held = plant.outputs()["wg_pos"]
    plant.advance(3.0, 37.5, 100.0, 4000.0)                 # inside the 6 % play after approaching from below
    assert plant.outputs()["wg_pos"] == pytest.approx(held, abs=0.05)
    plant.advance(3.0, 30.0, 100.0, 4000.0)
    assert plant.outputs()["wg_pos"] > held + 1.0


def test_pressure_shape_knob_switches_to_eq_2_4():
    o = settled(35.0, 4000, P.with_overrides({"actuator.pressure_shape": "linear"}))
    share = (74.0 - 35.0) / (74.0 - 8.2)
    assert o["p_wg"] == pytest.approx(share * o["p_ac"] + (1 - share) * o["p_bc"], abs=0.02)


def test_pulsation_knob_adds_the_exhaust_tone_at_n_over_30():
    plant = Plant(P.with_overrides({"sensor.pulsation_kPa": 2.0}))
    plant.advance(10.0, 40.0, 100.0, 3000.0)
    tone = []
    for _ in range(200):
        plant.step(40.0, 100.0, 3000.0)
        o = plant.outputs()
        tone.append(o["p_ic"] - o["p_ic_smooth"])
    tone = np.array(tone)
    assert np.sqrt(2.0 * np.mean(tone**2)) == pytest.approx(2.0, abs=0.02)
    spectrum = np.abs(np.fft.rfft(tone))
    freqs = np.fft.rfftfreq(len(tone), d=0.001)
    assert freqs[np.argmax(spectrum)] == pytest.approx(100.0, abs=5.0)       # 3000/30 Hz


@pytest.mark.parametrize("throttle, N, duty, p_amb, T_amb", [
    (0.0, 600.0, 0.0, 60.0, 230.0), (0.0, 10000.0, 100.0, 110.0, 330.0), (5.0, 1000.0, 50.0, 101.3, 298.0),
    (100.0, 10000.0, 100.0, 60.0, 330.0), (100.0, 600.0, 100.0, 110.0, 230.0), (30.0, 7000.0, 0.0, 80.0, 300.0),
])
def test_extreme_operating_points_stay_finite_and_physical(throttle, N, duty, p_amb, T_amb):
    plant = Plant(P, p_amb, T_amb)
    plant.advance(5.0, duty, throttle, N)
    plant.advance(0.5, 100.0 - duty, 100.0 - throttle, 0.5 * N)         # and an abrupt change of everything
    o = plant.outputs()
    assert all(math.isfinite(v) for v in o.values())
    assert 1.0 < o["p_im"] <= o["p_ic"] + 1.0 < 400.0 and 0.0 <= o["wg_pos"] <= 100.0
    assert o["p_bc"] <= p_amb and o["m_air"] >= 0.0 and o["w_tc"] >= 0.0


@pytest.mark.parametrize("duration", [math.nan, -1.0, math.inf])
def test_bad_advance_duration_raises(duration):
    plant = Plant(P)
    with pytest.raises(ScenarioError, match="duration_s"):
        plant.advance(duration, 40.0, 100.0, 3000.0)
    assert plant.t == 0.0
