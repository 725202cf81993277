"""Tests of the wastegate actuator submodels (thesis eq. 2.1, 2.4, 2.5, Table 2.1, appendix A.1)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ecuboost.plant import load_plant_parameters

from ecuboost.numeric import hysteresis, interp_clamped, position_from_pressure, pressure_linear, pressure_plateau, pressure_quadratic, quadratic_coefficients

TABLE_2_1 = {
    2000: (0.0866, 106.8), 2500: (0.3079, 106.2), 3000: (0.4598, 108.8), 3500: (0.8032, 113.4),
    4000: (0.8829, 112.5), 4500: (0.8273, 106.1), 5000: (0.9380, 109.7),
}


def test_shipped_position_table_is_table_2_1():
    p = load_plant_parameters()
    assert p["actuator.position_N_rpm"] == [float(n) for n in TABLE_2_1]
    assert p["actuator.position_k_pct_per_kPa"] == [k for k, _ in TABLE_2_1.values()]
    assert p["actuator.position_p0_kPa"] == [p0 for _, p0 in TABLE_2_1.values()]


def test_position_table_interpolates_in_speed_and_clamps_outside():
    N = np.array([float(n) for n in TABLE_2_1])
    k = np.array([v[0] for v in TABLE_2_1.values()])
    assert interp_clamped(2750.0, N, k) == pytest.approx((0.3079 + 0.4598) / 2)
    assert interp_clamped(3250.0, N, k) == pytest.approx(0.4598 + 0.25 * (0.8032 - 0.4598) * 2)
    assert interp_clamped(1000.0, N, k) == 0.0866
    assert interp_clamped(6500.0, N, k) == 0.9380
    for n, (kk, _) in TABLE_2_1.items():
        assert interp_clamped(float(n), N, k) == kk


def test_position_eq_2_1_hand_values_and_saturation():
    # 4000 rpm: k = 0.8829 %/kPa, p0 = 112.5 kPa
    assert position_from_pressure(150.0, 0.8829, 112.5) == pytest.approx(0.8829 * 37.5)
    assert position_from_pressure(112.5, 0.8829, 112.5) == 0.0
    assert position_from_pressure(101.0, 0.8829, 112.5) == 0.0
    assert position_from_pressure(300.0, 0.8829, 112.5) == 100.0


def test_linear_pressure_eq_2_4():
    p_ac, p_bc = 180.0, 99.0
    assert pressure_linear(0.0, p_ac, p_bc, 8.2, 74.0) == p_ac
    assert pressure_linear(8.2, p_ac, p_bc, 8.2, 74.0) == p_ac
    assert pressure_linear(74.0, p_ac, p_bc, 8.2, 74.0) == p_bc
    assert pressure_linear(100.0, p_ac, p_bc, 8.2, 74.0) == p_bc
    mid = (8.2 + 74.0) / 2
    assert pressure_linear(mid, p_ac, p_bc, 8.2, 74.0) == pytest.approx((p_ac + p_bc) / 2)
    # one third into the active region: two thirds of p_ac, one third of p_bc
    u = 8.2 + (74.0 - 8.2) / 3
    assert pressure_linear(u, p_ac, p_bc, 8.2, 74.0) == pytest.approx(2 / 3 * p_ac + 1 / 3 * p_bc)


def solve_conditions(p_ac, p_bc, u_min, u_max, alpha):
    """The three conditions of section 2.4.3 (eq. A.1-A.3) as a linear system, solved by numpy."""
    mid = (u_min + u_max) / 2
    A = np.array([[u_max**2, u_max, 1.0], [u_min**2, u_min, 1.0], [mid**2, mid, 1.0]])
    rhs = np.array([p_bc, p_ac, alpha * p_ac + (1 - alpha) * p_bc])
    return np.linalg.solve(A, rhs)


@settings(max_examples=60, deadline=None)
@given(p_ac=st.floats(105, 300), dp=st.floats(0.5, 150), u_min=st.floats(0, 40), span=st.floats(10, 60),
       alpha=st.floats(0.05, 0.95))
def test_quadratic_coefficients_meet_the_three_conditions(p_ac, dp, u_min, span, alpha):
    p_bc = p_ac - dp
    u_max = u_min + span
    a, b, c = quadratic_coefficients(p_ac, p_bc, u_min, u_max, alpha)
    np.testing.assert_allclose([a, b, c], solve_conditions(p_ac, p_bc, u_min, u_max, alpha), rtol=1e-7, atol=1e-7)
    poly = np.polynomial.Polynomial([c, b, a])
    assert poly(u_min) == pytest.approx(p_ac, abs=1e-8)
    assert poly(u_max) == pytest.approx(p_bc, abs=1e-8)
    assert poly((u_min + u_max) / 2) == pytest.approx(alpha * p_ac + (1 - alpha) * p_bc, abs=1e-8)


def test_thesis_quadratic_parameters_hand_worked():
    # u_min 12.5, u_max 94.5, alpha 0.25: with s = (u - u_min)/82 the polynomial is p_bc + (p_ac - p_bc)(1 - s)^2
    p_ac, p_bc = 200.0, 100.0
    for u in (12.5, 30.0, 53.5, 80.0, 94.5):
        s = (u - 12.5) / 82.0
        assert pressure_quadratic(u, p_ac, p_bc, 12.5, 94.5, 0.25) == pytest.approx(100.0 + 100.0 * (1 - s) ** 2)
    assert pressure_quadratic(5.0, p_ac, p_bc, 12.5, 94.5, 0.25) == p_ac
    assert pressure_quadratic(99.0, p_ac, p_bc, 12.5, 94.5, 0.25) == p_bc


def test_printed_a7_for_b_is_not_what_is_used():
    """A.7 as printed divides by (u_max - u_min) instead of its square; it breaks condition A.1/A.2."""
    p_ac, p_bc, u_min, u_max, alpha = 200.0, 100.0, 12.5, 94.5, 0.25
    a, b, c = quadratic_coefficients(p_ac, p_bc, u_min, u_max, alpha)
    a_printed = 2 * (1 - 2 * alpha) * (p_ac - p_bc) / (u_max - u_min) ** 2          # A.6
    b_printed = (1 + 2 * (1 - 2 * alpha) * (u_max**2 - u_min**2) / (u_max - u_min)) * (p_ac - p_bc) / (u_min - u_max)
    assert a == pytest.approx(a_printed)
    assert abs(b - b_printed) > 1.0
    # with the printed b, A.4 (difference of the end conditions) fails
    lhs = a_printed * (u_min**2 - u_max**2) + b_printed * (u_min - u_max)
    assert abs(lhs - (p_ac - p_bc)) > 100.0


def test_plateau_holds_p_ac_above_u_min_then_falls_to_p_bc():
    p_ac, p_bc = 180.0, 100.0
    assert pressure_plateau(12.5 + 2.9, p_ac, p_bc, 12.5, 94.5, 0.25, 3.0) == p_ac
    assert pressure_plateau(94.5, p_ac, p_bc, 12.5, 94.5, 0.25, 3.0) == p_bc
    assert pressure_plateau(40.0, p_ac, p_bc, 12.5, 94.5, 0.25, 3.0) > pressure_quadratic(40.0, p_ac, p_bc, 12.5,
                                                                                           94.5, 0.25)


def test_hysteresis_play():
    assert hysteresis(50.0, 50.0, 4.0) == 50.0
    assert hysteresis(51.9, 50.0, 4.0) == 50.0          # inside the play: held
    assert hysteresis(53.0, 50.0, 4.0) == 51.0          # pushed: trails by half the width
    assert hysteresis(47.0, 51.0, 4.0) == 49.0
    assert hysteresis(47.0, 51.0, 0.0) == 47.0          # no play: passes through
