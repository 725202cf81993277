"""Tests of the compressible restriction (eq. 2.2), compressor outlet temperature, p_ac/p_bc inversion (2.4.1)."""

import math

import pytest
from scipy.optimize import brentq

from ecuboost.numeric import compressor_outlet_temperature, critical_ratio, downstream_pressure, psi, restriction_flow, upstream_pressure

R, GAMMA = 287.0, 1.4


def test_critical_ratio_and_choked_psi_for_air():
    assert critical_ratio(1.4) == pytest.approx(0.528282, abs=1e-6)
    # choked Psi = sqrt(gamma (2/(gamma+1))^((gamma+1)/(gamma-1))) for gamma = 1.4: 0.684731
    assert psi(0.3, 1.4) == pytest.approx(0.684731, abs=1e-6)
    assert psi(0.3, 1.4) == psi(0.5, 1.4) == pytest.approx(psi(critical_ratio(1.4), 1.4))


def test_psi_subcritical_hand_value_and_zero_at_equal_pressures():
    # Pi = 0.9: sqrt(7 (0.9^(1/0.7) - 0.9^(2.4/1.4)))
    expected = math.sqrt(7.0 * (0.9 ** (2 / 1.4) - 0.9 ** (2.4 / 1.4)))
    assert psi(0.9, 1.4) == pytest.approx(expected, rel=1e-12)
    assert expected == pytest.approx(0.4226, abs=1e-4)
    assert psi(1.0, 1.4) == 0.0


def test_restriction_flow_eq_2_2a_units_and_direction():
    m = restriction_flow(200.0, 180.0, 330.0, 1.0e-3, R, GAMMA)
    assert m == pytest.approx(200e3 / math.sqrt(R * 330.0) * 1.0e-3 * psi(0.9, GAMMA), rel=1e-12)
    assert restriction_flow(180.0, 200.0, 330.0, 1.0e-3, R, GAMMA) == pytest.approx(-m)


def test_compressor_outlet_temperature_as_meant():
    # Pi 2, eta 0.7, T_bc 298 K: 298 (1 + (2^(0.4/1.4) - 1)/0.7) = 391.2 K
    assert compressor_outlet_temperature(298.0, 2.0, 0.7, GAMMA) == pytest.approx(298 * (1 + (2 ** (2 / 7) - 1) / 0.7))
    assert compressor_outlet_temperature(298.0, 2.0, 0.7, GAMMA) == pytest.approx(391.2, abs=0.1)
    assert compressor_outlet_temperature(298.0, 1.0, 0.7, GAMMA) == 298.0


@pytest.mark.parametrize("p_ic, m", [(120.0, 0.04), (160.0, 0.10), (210.0, 0.17)])
def test_p_ac_iteration_meets_its_tolerance_in_a_few_iterations(p_ic, m):
    p_bc, T_bc, eta, area = 99.0, 298.0, 0.72, 1.0e-3

    def residual(p_ac):
        T_ac = compressor_outlet_temperature(T_bc, p_ac / p_bc, eta, GAMMA)
        return restriction_flow(p_ac, p_ic, T_ac, area, R, GAMMA) - m

    truth = brentq(residual, p_ic, 2 * p_ic, xtol=1e-10)
    p_ac, iterations = upstream_pressure(p_ic, m, T_bc, p_bc, eta, area, R, GAMMA, 0.01, p_ic + 5.0)
    assert abs(p_ac - truth) < 0.01
    assert 1 <= iterations <= 6
    tight, _ = upstream_pressure(p_ic, m, T_bc, p_bc, eta, area, R, GAMMA, 1e-8, p_ic + 5.0)
    assert abs(tight - truth) < 1e-6


def test_p_ac_iteration_stops_when_the_change_is_below_tolerance():
    args = (150.0, 0.1, 298.0, 99.0, 0.72, 1.0e-3, R, GAMMA)
    coarse, n_coarse = upstream_pressure(*args, 5.0, 145.0)
    fine, n_fine = upstream_pressure(*args, 0.01, 145.0)
    assert n_coarse < n_fine
    assert abs(coarse - fine) < 5.0


def test_p_bc_from_ambient_inverts_eq_2_2():
    for m in (0.01, 0.08, 0.2):
        truth = brentq(lambda p: restriction_flow(101.3, p, 298.0, 2.4e-3, R, GAMMA) - m, 60.0, 101.3, xtol=1e-10)
        for guess in (101.3, 95.0, 80.0):
            assert downstream_pressure(101.3, 298.0, m, 2.4e-3, R, GAMMA, 1e-4, guess) == pytest.approx(truth, abs=1e-3)
    assert downstream_pressure(101.3, 298.0, 0.0, 2.4e-3, R, GAMMA, 1e-4, 100.0) == 101.3


def test_p_bc_beyond_choked_flow_is_the_critical_pressure():
    choked = 101.3e3 / math.sqrt(R * 298.0) * 2.4e-3 * psi(0.5, GAMMA)
    p = downstream_pressure(101.3, 298.0, 1.5 * choked, 2.4e-3, R, GAMMA, 1e-4, 100.0)
    assert p == pytest.approx(101.3 * critical_ratio(GAMMA))
