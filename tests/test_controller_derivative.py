"""The filtered derivative (thesis eq. 3.4) against scipy.signal: exact discrete and continuous responses."""

import numpy as np
import pytest
from scipy import signal

from ecuboost.controller import OUT_D, Controller

from calibrations import controller_calibration


def derivative_only(Ts, Kd, Tf, beta_d=0.0):
    """Return a Controller whose output carries only the derivative term (Kp = Ki = 0; the term is read before the clamp)."""
    cal = controller_calibration().updated({
        "Ts": Ts,
        "pid": {"Kp": 0.0, "Ki": 0.0, "Kd": Kd, "Tf": Tf, "beta_d": beta_d, "u_lo": 0.0, "u_hi": 100.0},
        "feedforward": {"duty": [[0.0] * 5] * 5},
    })
    return Controller(cal)


def run_d(ctl, r, y, N=3000.0):
    """Return the derivative term (%) of each tick for reference r and measurement y (kPa)."""
    return np.array([(ctl.step(rk, yk, N), ctl.out[OUT_D])[1] for rk, yk in zip(r, y)])


@pytest.mark.parametrize(("Ts", "Tf"), [(0.01, 0.05), (0.002, 0.01), (0.01, 0.001), (0.02, 0.3)])
def test_matches_backward_euler_discretisation_of_s_over_tf_s_plus_1(Ts, Tf):
    rng = np.random.default_rng(3)
    n = 300
    t = np.arange(n) * Ts
    y = 150.0 + 20.0 * np.sin(2 * np.pi * 1.5 * t) + rng.normal(0.0, 2.0, n)
    Kd = 0.07
    # Eq. 3.4 is the backward-difference (s = (1 - 1/z)/Ts) form of -Kd*s/(Tf*s + 1) acting on y.
    num, den, _ = signal.cont2discrete(([-Kd, 0.0], [Tf, 1.0]), Ts, method="backward_diff")
    expected = signal.lfilter(np.ravel(num), den, y - y[0])
    got = run_d(derivative_only(Ts, Kd, Tf), np.full(n, 150.0), y)
    np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-9)


def test_zero_tf_is_the_plain_backward_difference():
    y = np.array([150.0, 151.0, 149.5, 149.5, 155.0])
    got = run_d(derivative_only(0.01, 0.2, 0.0), np.full(y.size, 150.0), y)
    np.testing.assert_allclose(got, np.r_[0.0, -0.2 * np.diff(y) / 0.01], rtol=1e-12)


def continuous_error(Ts, Tf=0.02, Kd=0.1, f_hz=2.0, amp=20.0, duration=1.0):
    """Return the largest |D_tick - D_continuous| (%) for a sine in y, D_continuous from scipy.signal.lsim."""
    t = np.arange(int(round(duration / Ts))) * Ts
    y = 150.0 + amp * np.sin(2 * np.pi * f_hz * t)
    _, d_cont, _ = signal.lsim(([-Kd, 0.0], [Tf, 1.0]), y - y[0], t)
    got = run_d(derivative_only(Ts, Kd, Tf), np.full(t.size, 150.0), y)
    return np.max(np.abs(got - d_cont)), np.max(np.abs(d_cont))


def test_approaches_continuous_filtered_derivative_for_small_ts():
    Ts, Tf = 1e-4, 0.02
    err_fine, peak = continuous_error(Ts=Ts, Tf=Tf)
    err_coarse, _ = continuous_error(Ts=2 * Ts, Tf=Tf)
    # Backward Euler is first order: the error stays below Ts/(2*Tf) of the peak and halves with Ts.
    assert err_fine < Ts / (2 * Tf) * peak
    assert 1.8 < err_coarse / err_fine < 2.2


def test_no_kick_on_first_tick_or_reference_step():
    ctl = derivative_only(0.01, 0.1, 0.05)
    r = np.r_[np.full(10, 150.0), np.full(10, 190.0)]
    d = run_d(ctl, r, np.full(20, 160.0))
    assert np.all(d == 0.0)


def test_setpoint_weight_beta_d_weights_the_reference_step():
    Ts, Kd, Tf, beta = 0.01, 0.1, 0.05, 0.5
    ctl = derivative_only(Ts, Kd, Tf, beta_d=beta)
    d = run_d(ctl, [150.0, 150.0, 190.0, 190.0], [160.0] * 4)
    kick = Kd * beta * 40.0 / (Tf + Ts)
    np.testing.assert_allclose(d, [0.0, 0.0, kick, kick * Tf / (Tf + Ts)], rtol=1e-12)


def test_derivative_uses_speed_dependent_tf_and_kd():
    Ts = 0.01
    cal = controller_calibration().updated({
        "pid": {"Kp": 0.0, "Ki": 0.0, "Kd": {"N": [2000.0, 4000.0], "value": [0.1, 0.3]},
                "Tf": {"N": [2000.0, 4000.0], "value": [0.02, 0.06]}},
    })
    ctl = Controller(cal)
    d = run_d(ctl, [150.0] * 2, [150.0, 152.0], N=3000.0)
    # At 3000 rpm: Kd = 0.2, Tf = 0.04; d_2 = -(152 - 150)/(0.04 + 0.01) = -40 kPa/s.
    np.testing.assert_allclose(d, [0.0, 0.2 * -40.0], rtol=1e-12)
