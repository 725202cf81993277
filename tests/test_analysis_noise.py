"""White noise of logged series and the logged duty's noise on the boost path (errors in variables)."""

import numpy as np
import pytest

import synthetic
from ecuboost.analysis import extend, loading, noise, sensing, submodels, validation
from ecuboost.analysis.effects import MIN_GAIN
from ecuboost.analysis.model import actuator_overrides, nominal_model
from oracles import ORACLES


def test_a_duty_held_at_its_cap_does_not_hide_the_noise_of_the_rest():
    # a smooth ramp with white noise of 0.4 %, then 60 % of the record held at a 70 % cap (a spool): the robust
    # second-difference estimate over all samples sees mostly zeros, the one over moving samples does not
    rng = np.random.default_rng(3)
    free = np.linspace(20.0, 60.0, 2000) + rng.normal(0.0, 0.4, 2000)
    x = np.concatenate([np.full(3000, 70.0), free])
    assert noise.series_noise(x) < 0.2
    assert abs(noise.moving_noise(x) - 0.4) < 0.04
    moving = noise.moving_samples(x)
    assert not moving[:3000].any() and moving[3001:].all()


def test_quantised_flats_are_held_samples():
    x = np.array([1.0, 1.0, 2.0, 3.0, 3.0, 3.0, 4.0])
    assert noise.moving_samples(x).tolist() == [False, False, True, False, False, False, True]


def test_the_noise_of_a_jittered_log_is_that_of_its_logged_samples_not_of_the_resampled_grid():
    # white noise of std 1 logged at jittered times: the uniform grid interpolates between neighbours, which
    # averages the noise away (the grid's own estimate is low); the dataset keeps the logged samples' noise
    rng = np.random.default_rng(4)
    t = np.arange(3000) * 0.1 + rng.uniform(-0.03, 0.03, 3000)
    cols = {"t": t, "wg_dc": 50.0 + rng.normal(0.0, 1.0, 3000)}
    data = loading.prepare(cols, "jittered")
    assert abs(data.noise("wg_dc") - 1.0) < 0.08
    assert noise.moving_noise(data["wg_dc"]) < 0.9


def boost_path(seed):
    """The boost submodel of clean pull ``seed`` with its nominal model set, and that model."""
    cols, _, cal = synthetic.generate_pull(seed, {})
    data = loading.prepare(cols, f"pull {seed}")
    subs = submodels.build(data, validation.choose(data), None, cal)[0]
    model = nominal_model()
    for sub in subs.values():
        model = sub.fit_free(model)
    sub = subs["boost"]
    sub.nominal = model
    return sub, model


def test_the_duty_noise_share_equals_the_mean_over_white_noise_draws_of_the_replayed_plant():
    # the combs' estimate against its definition: the mean over independent draws of white noise (std the logged
    # duty's noise, on every moving sample) of the squared change it makes to the replayed p_ic, through the sensor
    sub, model = boost_path(9509)
    d = sub.data
    sigma = d.noise("wg_dc")
    moving = noise.moving_samples(d["wg_dc"])
    moving[0] = False
    base = sub.simulate(model)["p_ic"]
    rng = np.random.default_rng(11)
    draws = []
    for _ in range(40):
        out = sub.run_plant(actuator_overrides(model), True, duty_pct=d["wg_dc"] + rng.normal(0.0, sigma, len(d)) * moving)
        draws.append(out["p_ic"] - base)
    for lag_s, gain in ((0.0, 1.0), (0.3, 1.1)):
        sensed = model.with_sensor("p_ic", lag_s=lag_s, gain=gain)
        expected = np.mean([np.sum((gain * sensing.sensor_lag(d["t"], x, lag_s))[sub.usable] ** 2) for x in draws])
        got = sub.input_noise_sse(sensed, sub.usable)
        assert abs(got / expected - 1.0) < 0.2, (lag_s, got, expected)


def test_a_slow_log_of_a_noisy_duty_is_no_sensor_lag():
    # a clean closed-loop pull at 12.6 Hz: replayed, the logged samples of the ECU's noisy duty make boost
    # fluctuations the real plant averaged away, and smoothing the prediction takes them off; net of that share
    # the lag gains nothing
    cols, _, cal = synthetic.generate_pull(9509, {})
    analysis = extend.analyse(loading.prepare(cols, "pull 9509"), calibration=cal)
    lag = next(f for f in analysis.findings if f.name == "sensor_lag" and f.signal == "p_ic")
    held_out = lag.gain["heldout"]
    net = held_out["net_of_input_noise"]
    assert held_out["relative_gain"] > MIN_GAIN and net["input_noise_before"] > net["input_noise_after"]
    assert net["relative_gain"] < MIN_GAIN and not lag.supported


def test_a_sensor_lag_in_a_closed_loop_pull_is_still_found():
    # 7 s at 20 Hz: without noise the lag comes out exact; with the ECU and the log reading 0.3 kPa of noise the
    # duty is noisy too, and the lag is still supported (its estimate then scatters by about two samples)
    for noise_kPa in (0.0, None):
        cols, truth, cal = synthetic.generate_pull(9304, {"sensor_lag": {"lag_s": 0.29}}, noise_kPa=noise_kPa)
        data = loading.prepare(cols, "pull 9304")
        analysis = extend.analyse(data, calibration=cal)
        lag = next(f for f in analysis.findings if f.name == "sensor_lag" and f.signal == "p_ic")
        assert lag.supported
        if noise_kPa == 0.0:
            assert ORACLES["sensor_lag"].matches(truth["sensor_lag"], lag.parameters, data.fs_hz)
        else:
            assert abs(lag.parameters["lag_s"] - 0.29) < 3.0 / data.fs_hz


def test_the_centred_mean_equals_numpy_convolution_inside_and_keeps_its_window_whole_at_the_ends():
    x = np.random.default_rng(5).normal(size=40)
    got = sensing.centred_mean(x, 6)
    inside = np.convolve(x, np.ones(6) / 6.0, "valid")  # samples j..j+5 are the window of sample j + 3
    assert np.allclose(got[3:38], inside) and np.allclose(got[:3], inside[0]) and np.allclose(got[38:], inside[-1])


def test_a_duty_noise_kick_that_would_leave_the_duty_range_is_turned_the_other_way():
    from ecuboost.analysis.boost import kicked_duty

    duty = np.array([50.0, 99.99, 0.01, 100.0])
    kick = np.array([0.5, 0.5, -0.5, 0.0])
    assert kicked_duty(duty, kick) == pytest.approx([50.5, 99.49, 0.51, 100.0])
