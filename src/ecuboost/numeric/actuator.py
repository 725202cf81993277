"""Duty (%) -> actuator pressure (kPa) -> wastegate position (%), thesis chapter 2.

Duty 0 feeds p_ac (open), 100 feeds p_bc (closed), section 2.4.1.
"""


from ecuboost.numeric.compiled import kernel

SHAPE_LINEAR = 0
SHAPE_QUADRATIC = 1
SHAPE_PLATEAU = 2
SHAPES = {"linear": SHAPE_LINEAR, "quadratic": SHAPE_QUADRATIC, "quadratic_plateau": SHAPE_PLATEAU}
"""Pressure-map shapes by name: eq. 2.4, eq. 2.5, and eq. 2.5 held at p_ac a few % above u_min."""


@kernel
def position_from_pressure(p_wg_kPa, k_pct_per_kPa, p0_kPa):
    """Position (%) from actuator pressure (kPa), eq. 2.1, in [0, 100]."""
    pos = k_pct_per_kPa * (p_wg_kPa - p0_kPa)
    return min(max(pos, 0.0), 100.0)


@kernel
def pressure_linear(wg_dc_pct, p_ac_kPa, p_bc_kPa, u_min_pct, u_max_pct):
    """Actuator pressure (kPa) from duty (%), linear, eq. 2.4."""
    if wg_dc_pct <= u_min_pct:
        return p_ac_kPa
    if wg_dc_pct >= u_max_pct:
        return p_bc_kPa
    span = u_max_pct - u_min_pct
    return p_ac_kPa * (u_max_pct - wg_dc_pct) / span + p_bc_kPa * (wg_dc_pct - u_min_pct) / span


@kernel
def quadratic_coefficients(p_ac_kPa, p_bc_kPa, u_min_pct, u_max_pct, alpha):
    """(a kPa/%^2, b kPa/%, c kPa) of eq. 2.5, section 2.4.3."""
    span = u_max_pct - u_min_pct
    dp = p_ac_kPa - p_bc_kPa
    a = 2.0 * (1.0 - 2.0 * alpha) * dp / (span * span)
    b = -dp / span - a * (u_max_pct + u_min_pct)
    c = p_bc_kPa - a * u_max_pct * u_max_pct - b * u_max_pct
    return a, b, c


@kernel
def pressure_quadratic(wg_dc_pct, p_ac_kPa, p_bc_kPa, u_min_pct, u_max_pct, alpha):
    """Actuator pressure (kPa) from duty (%), eq. 2.5."""
    if wg_dc_pct <= u_min_pct:
        return p_ac_kPa
    if wg_dc_pct >= u_max_pct:
        return p_bc_kPa
    a, b, c = quadratic_coefficients(p_ac_kPa, p_bc_kPa, u_min_pct, u_max_pct, alpha)
    return (a * wg_dc_pct + b) * wg_dc_pct + c


@kernel
def pressure_plateau(wg_dc_pct, p_ac_kPa, p_bc_kPa, u_min_pct, u_max_pct, alpha, plateau_pct):
    """Eq. 2.5 held at p_ac to u_min + plateau (%), 2.4.3."""
    return pressure_quadratic(wg_dc_pct, p_ac_kPa, p_bc_kPa, u_min_pct + plateau_pct, u_max_pct, alpha)


@kernel
def actuator_pressure(shape, wg_dc_pct, p_ac_kPa, p_bc_kPa, u_min_pct, u_max_pct, alpha, plateau_pct):
    """Actuator pressure (kPa) from duty (%), shape SHAPE_*."""
    if shape == SHAPE_LINEAR:
        return pressure_linear(wg_dc_pct, p_ac_kPa, p_bc_kPa, u_min_pct, u_max_pct)
    if shape == SHAPE_PLATEAU:
        return pressure_plateau(wg_dc_pct, p_ac_kPa, p_bc_kPa, u_min_pct, u_max_pct, alpha, plateau_pct)
    return pressure_quadratic(wg_dc_pct, p_ac_kPa, p_bc_kPa, u_min_pct, u_max_pct, alpha)


@kernel
def hysteresis(wg_dc_pct, held_pct, width_pct):
    """Duty (%) the solenoid sees through a play of total width (%) around the held duty (%)."""
    half = 0.5 * width_pct
    if wg_dc_pct > held_pct + half:
        return wg_dc_pct - half
    if wg_dc_pct < held_pct - half:
        return wg_dc_pct + half
    return held_pct
