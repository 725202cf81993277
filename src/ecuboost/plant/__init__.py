"""Plant simulator: the turbocharged-engine mean value model carrying the thesis' wastegate actuator.

``parameters`` (the parameter file), ``conditions`` (ambient, step, warm-up), ``layout`` (state and output indices), ``engine`` (the mean
value engine model and one plant step), ``stepper`` (the Python-steppable ``Plant``), ``plot``.
The thesis equations it is built from live in :mod:`ecuboost.numeric`; closed-loop and scheduled
runs in :mod:`ecuboost.sim`.
"""

from ecuboost.plant.conditions import Conditions
from ecuboost.plant.layout import OUTPUT_NAMES
from ecuboost.plant.parameters import PlantParameters, default_plant_path, load_plant_parameters
from ecuboost.plant.stepper import Plant

__all__ = ["Conditions", "OUTPUT_NAMES", "Plant", "PlantParameters", "default_plant_path", "load_plant_parameters"]
