"""Numeric core: one compiled kernel per thesis equation, plus table look-up; numpy/numba/scipy only.

Units: kPa, %, rpm, K, kg/s, s.
"""

from ecuboost.numeric.actuator import (
    SHAPES, actuator_pressure, hysteresis, position_from_pressure, pressure_linear, pressure_plateau,
    pressure_quadratic, quadratic_coefficients,
)
from ecuboost.numeric.dynamics import (
    delay_length, delay_step, first_order_step, lag_factor, position_coefficients, position_step, position_zoh,
)
from ecuboost.numeric.restriction import (
    compressor_outlet_temperature, critical_ratio, downstream_pressure, psi, restriction_flow, upstream_for_psi,
    upstream_pressure,
)
from ecuboost.numeric.sensors import apparent_frequency_Hz, lowpass, pulsation_frequency_Hz
from ecuboost.numeric.tables import interp_clamped

__all__ = [
    "SHAPES", "actuator_pressure", "hysteresis", "interp_clamped", "position_from_pressure", "pressure_linear",
    "pressure_plateau", "pressure_quadratic", "quadratic_coefficients",
    "delay_length", "delay_step", "first_order_step", "lag_factor", "position_coefficients", "position_step",
    "position_zoh",
    "compressor_outlet_temperature", "critical_ratio", "downstream_pressure", "psi", "restriction_flow",
    "upstream_for_psi", "upstream_pressure",
    "apparent_frequency_Hz", "lowpass", "pulsation_frequency_Hz",
]
