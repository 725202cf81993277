"""The numeric core: the compile decorator, table interpolation and one kernel per thesis equation.

``compiled`` (the ``kernel`` decorator and its cache key), ``tables`` (clamped 1-D/2-D look-up),
``actuator`` (eq. 2.1, 2.4, 2.5, hysteresis), ``restriction`` (eq. 2.2, 2.3, section 2.4.1),
``dynamics`` (section 2.6: first-order lag, position dynamics, transport delay), ``sensors``
(pulsation frequency, aliasing, the 2 Hz low-pass). Units: kPa, %, rpm, K, kg/s, s.
Everything here imports only numpy, numba and scipy; the plant, the controller, the analysis and
the tests all call these functions, so each equation exists once (docs/architecture.md).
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
