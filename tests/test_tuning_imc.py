"""IMC-PID gains (eq. 3.3) and the derivative filter choice."""

import numpy as np
import pytest
from scipy import signal

from ecuboost.tuning.imc import derivative_filter, design, imc_gains


def test_eq_3_3_hand_worked():
    # K = 2 kPa/%, zeta = 0.5, T = 0.4 s, lambda = 1.3 s: lambda*K = 2.6
    Kp, Ki, Kd = imc_gains(2.0, 0.5, 0.4, 1.3)
    assert Kp == pytest.approx(0.4 / 2.6)
    assert Ki == pytest.approx(1 / 2.6)
    assert Kd == pytest.approx(0.16 / 2.6)


@pytest.mark.parametrize("K, zeta, T, lam", [(1.2, 0.5, 0.25, 1.3), (0.4, 1.0, 0.8, 1.7), (3.0, 0.3, 0.1, 0.5)])
def test_closed_loop_is_first_order_with_time_constant_lambda(K, zeta, T, lam):
    # ideal PID times the model; the closed loop must be 1/(lambda s + 1) (appendix B.1)
    Kp, Ki, Kd = imc_gains(K, zeta, T, lam)
    loop_num = np.polymul([Kd, Kp, Ki], [K])
    loop_den = np.polymul([1.0, 0.0], [T * T, 2 * T * zeta, 1.0])
    t = np.linspace(0, 6 * lam, 601)
    _, y = signal.step(signal.lti(loop_num, np.polyadd(loop_den, loop_num)), T=t)
    assert np.allclose(y, 1 - np.exp(-t / lam), atol=1e-6)


def test_dead_time_adds_to_lambda():
    assert imc_gains(1.5, 0.7, 0.3, 1.3, delay_s=0.2) == pytest.approx(imc_gains(1.5, 0.7, 0.3, 1.5))


@pytest.mark.parametrize("bad", [dict(K=0.0), dict(K=-1.0), dict(zeta=0.0), dict(T_s=-0.1), dict(lam_s=0.0),
                                 dict(delay_s=-0.01)])
def test_rejects_nonphysical_models(bad):
    args = dict(K=1.0, zeta=0.5, T_s=0.3, lam_s=1.3, delay_s=0.0) | bad
    with pytest.raises(ValueError):
        imc_gains(**args)


def test_filter_is_tenth_of_derivative_time_but_at_least_two_samples():
    assert derivative_filter(0.5, 0.3, 0.001) == pytest.approx(0.03)  # Td = T/(2 zeta) = 0.3 s
    assert derivative_filter(0.5, 0.3, 0.02) == pytest.approx(0.04)
    gains = design(1.0, 0.5, 0.3, 1.3, 0.01)
    assert gains.Kd / gains.Kp / gains.Tf == pytest.approx(10.0)
