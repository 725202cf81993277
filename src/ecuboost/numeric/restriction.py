"""Compressible-flow restriction (thesis eq. 2.2, 2.3), p_bc and p_ac of section 2.4.1.

kPa, K, kg/s, m^2, R in J/(kg K).
"""

import math

from ecuboost.numeric.compiled import kernel


@kernel
def critical_ratio(gamma):
    """Pressure ratio below which eq. 2.2c chokes."""
    return (2.0 / (gamma + 1.0)) ** (gamma / (gamma - 1.0))


@kernel
def psi_squared(pi, x, gamma):
    """(Psi^2, dPsi^2/dpi), eq. 2.2c unchoked; x = pi^((gamma-1)/gamma)."""
    c2 = 2.0 * gamma / (gamma - 1.0)
    a = x ** (2.0 / (gamma - 1.0))  # pi^(2/gamma)
    b = a * x                        # pi^((gamma+1)/gamma)
    return c2 * (a - b), c2 * (2.0 / gamma * a - (gamma + 1.0) / gamma * b) / pi


@kernel
def psi(pi, gamma):
    """Psi(pi = p_aft/p_bef), eq. 2.2c, choked below the critical ratio."""
    pi = min(max(pi, critical_ratio(gamma)), 1.0)
    value, _ = psi_squared(pi, pi ** ((gamma - 1.0) / gamma), gamma)
    return math.sqrt(max(value, 0.0))


@kernel
def restriction_flow(p_bef_kPa, p_aft_kPa, T_bef_K, area_m2, R, gamma):
    """Mass flow (kg/s) p_bef -> p_aft (kPa), eq. 2.2a; negative when reversed."""
    if p_aft_kPa > p_bef_kPa:
        return -restriction_flow(p_aft_kPa, p_bef_kPa, T_bef_K, area_m2, R, gamma)
    return 1000.0 * p_bef_kPa / math.sqrt(R * T_bef_K) * area_m2 * psi(p_aft_kPa / p_bef_kPa, gamma)


@kernel
def compressor_outlet_temperature(T_bc_K, pi_c, eta_c, gamma):
    """T_ac (K) = T_bc (1 + (pi_c^((gamma-1)/gamma) - 1)/eta_c), eq. 2.3 as meant."""
    return outlet_temperature_from_head(T_bc_K, pi_c ** ((gamma - 1.0) / gamma) - 1.0, eta_c)


@kernel
def outlet_temperature_from_head(T_bc_K, head, eta_c):
    """Eq. 2.3 T_ac (K) from head pi_c^((gamma-1)/gamma) - 1."""
    return T_bc_K * (1.0 + head / eta_c)


@kernel
def downstream_pressure(p_bef_kPa, T_bef_K, m_kg_s, area_m2, R, gamma, tol_kPa, p_guess_kPa):
    """Pressure (kPa) after a restriction passing m_kg_s: eq. 2.2 by Newton."""
    if m_kg_s <= 0.0:
        return p_bef_kPa
    x_crit = 2.0 / (gamma + 1.0)
    target = (m_kg_s * math.sqrt(R * T_bef_K) / (1000.0 * p_bef_kPa * area_m2)) ** 2
    pi = min(p_guess_kPa / p_bef_kPa, 1.0)
    for _ in range(50):  # Newton steps on Psi(pi)^2 = target
        x = pi ** ((gamma - 1.0) / gamma) if pi > 0.0 else 0.0
        if x <= x_crit:
            return p_bef_kPa * critical_ratio(gamma)
        value, slope = psi_squared(pi, x, gamma)
        step = (value - target) / slope
        pi = min(pi - step, 1.0)
        if abs(step) * p_bef_kPa < tol_kPa:
            break
    return p_bef_kPa * pi


@kernel
def upstream_for_psi(p_aft_kPa, g, gamma):
    """p (kPa) with p Psi(p_aft/p) = g p_aft, exact (2.4.1)."""
    if g <= 0.0:
        return p_aft_kPa
    c2 = 2.0 * gamma / (gamma - 1.0)
    # (Psi/pi)^2 = c2 (x^2 - x) with x = pi^((1-gamma)/gamma) >= 1; choked when x > (gamma+1)/2
    x = 0.5 * (1.0 + math.sqrt(1.0 + 4.0 * g * g / c2))
    if x > 0.5 * (gamma + 1.0):
        return p_aft_kPa * g / psi(critical_ratio(gamma), gamma)
    return p_aft_kPa * x ** (gamma / (gamma - 1.0))


@kernel
def upstream_pressure(p_aft_kPa, m_kg_s, T_bc_K, p_bc_kPa, eta_c, area_m2, R, gamma, tol_kPa, p_guess_kPa):
    """(p_ac kPa, iterations) from p_ic and flow, section 2.4.1."""
    p_ac = p_guess_kPa
    for it in range(1, 51):
        T_ac = compressor_outlet_temperature(T_bc_K, max(p_ac / p_bc_kPa, 1.0), eta_c, gamma)
        g = m_kg_s * math.sqrt(R * T_ac) / (1000.0 * area_m2 * p_aft_kPa)
        p_new = upstream_for_psi(p_aft_kPa, g, gamma)
        if abs(p_new - p_ac) < tol_kPa:
            return p_new, it
        p_ac = p_new
    return p_ac, 50
