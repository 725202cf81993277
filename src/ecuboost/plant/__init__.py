"""Plant simulator: the thesis' wastegate actuator model (chapter 2) on a turbocharged-engine mean value model.

Submodels: ``actuator`` (eq. 2.1, 2.4, 2.5), ``restriction`` (eq. 2.2, 2.3, section 2.4.1),
``dynamics`` (section 2.6), ``parameters`` (the parameter file), ``engine`` (the mean value
engine model and one plant step), ``stepper`` (the Python-steppable ``Plant``), ``simulate``
(compiled open- and closed-loop runs on a ``Schedule``), ``scenario`` (scenario files),
``sensors`` (pulsation frequency, aliasing, the 2 Hz low-pass).
"""

from ecuboost.plant.actuator import (
    SHAPES, actuator_pressure, hysteresis, interp_clamped, position_from_pressure, pressure_linear,
    pressure_plateau, pressure_quadratic, quadratic_coefficients,
)
from ecuboost.plant.cache import drop_stale_index
from ecuboost.plant.dynamics import (
    delay_length, delay_step, first_order_step, lag_factor, position_coefficients, position_step, position_zoh,
)
from ecuboost.plant.parameters import PlantParameters, default_plant_path, load_plant_parameters
from ecuboost.plant.layout import OUTPUT_NAMES
from ecuboost.plant.restriction import (
    compressor_outlet_temperature, critical_ratio, downstream_pressure, psi, restriction_flow, upstream_for_psi,
    upstream_pressure,
)
from ecuboost.plant.scenario import Scenario, load_scenario
from ecuboost.plant.schedule import Schedule
from ecuboost.plant.sensors import apparent_frequency_Hz, lowpass, pulsation_frequency_Hz
from ecuboost.plant.simulate import ROW_NAMES, simulate_closed_loop, simulate_open_loop, simulate_scenario
from ecuboost.plant.stepper import Plant

__all__ = [
    "SHAPES", "actuator_pressure", "hysteresis", "interp_clamped", "position_from_pressure", "pressure_linear",
    "pressure_plateau", "pressure_quadratic", "quadratic_coefficients",
    "delay_length", "delay_step", "first_order_step", "lag_factor", "position_coefficients", "position_step",
    "position_zoh",
    "PlantParameters", "default_plant_path", "load_plant_parameters",
    "compressor_outlet_temperature", "critical_ratio", "downstream_pressure", "psi", "restriction_flow",
    "upstream_for_psi", "upstream_pressure",
    "OUTPUT_NAMES", "ROW_NAMES", "Plant", "Schedule", "simulate_open_loop", "simulate_closed_loop",
    "simulate_scenario", "Scenario", "load_scenario", "apparent_frequency_Hz", "lowpass", "pulsation_frequency_Hz",
]

drop_stale_index()  # before any compiled function is first called and loaded from the cache
