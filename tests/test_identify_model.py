"""The corrected eq. 3.2b step response against scipy.signal, and the overshoot/peak relations."""

import math

import numpy as np
import pytest
from scipy import signal

from ecuboost.tuning import model


@pytest.mark.parametrize("zeta", [0.1, 0.45, 0.8, 0.999999, 1.0, 1.000001, 1.7, 4.0])
@pytest.mark.parametrize("K, T", [(0.9, 0.3), (2.5, 1.4)])
def test_step_matches_scipy(zeta, K, T):
    t = np.linspace(0.0, 12.0 * T * max(zeta, 1.0), 2001)
    _, expected = signal.step(signal.lti([K], [T * T, 2.0 * T * zeta, 1.0]), T=t)
    assert np.allclose(model.step_response(t, K, zeta, T), expected, rtol=0, atol=1e-9 * K)


def test_printed_exponent_is_wrong():
    # eq. 3.2b as printed uses exp(-zeta t); with T != 1 it disagrees with the transfer function
    K, zeta, T = 1.0, 0.5, 0.3
    t = np.linspace(0.0, 2.0, 201)
    _, exact = signal.step(signal.lti([K], [T * T, 2 * T * zeta, 1.0]), T=t)
    w = math.sqrt(1 - zeta ** 2)
    printed = K * (1 - np.exp(-zeta * t) / w * np.sin(w / T * t + math.acos(zeta)))
    assert np.max(np.abs(printed - exact)) > 0.1
    corrected = K * (1 - np.exp(-zeta * t / T) / w * np.sin(w / T * t + math.acos(zeta)))
    assert np.allclose(corrected, exact, atol=1e-9)


def test_dead_time_and_step_size_shift_and_scale():
    t = np.linspace(0.0, 5.0, 501)
    y = model.step_response(t, 1.3, 0.6, 0.4, delay_s=0.25, du=-7.0)
    assert np.all(y[t < 0.25] == 0.0)
    assert np.allclose(y[t >= 0.25], -7.0 * model.step_response(t[t >= 0.25] - 0.25, 1.3, 0.6, 0.4))


@pytest.mark.parametrize("zeta", [0.2, 0.5, 0.7, 0.9])
def test_overshoot_and_peak_time_against_sampled_response(zeta):
    T = 0.35
    _, y = signal.step(signal.lti([1.0], [T * T, 2 * T * zeta, 1.0]), T=np.linspace(0, 20 * T, 200001))
    t = np.linspace(0, 20 * T, 200001)
    k = int(np.argmax(y))
    assert model.overshoot(zeta) == pytest.approx(y[k] - 1.0, abs=1e-6)
    assert model.peak_time(zeta, T) == pytest.approx(t[k], abs=2e-4)
    assert model.zeta_from_overshoot(y[k] - 1.0) == pytest.approx(zeta, abs=1e-5)


def test_crossing_and_settling_times():
    # critically damped: 1 - (1 + x) e^-x = 0.5 at x = 1.6783469900166608 (hand-solved by Newton)
    assert model.crossing_time(0.5, 1.0, 2.0) == pytest.approx(2 * 1.6783469900166608, rel=1e-9)
    t = np.linspace(0, 30, 300001)
    _, y = signal.step(signal.lti([1.0], [0.25, 2 * 0.5 * 0.3, 1.0]), T=t)
    last_out = t[np.flatnonzero(np.abs(y - 1) > 0.02)[-1]]
    assert model.settling_time(0.3, 0.5) == pytest.approx(last_out, abs=2e-3)
