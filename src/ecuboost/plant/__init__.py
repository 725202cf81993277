"""Plant simulator: a turbocharged-engine mean value model with the thesis' wastegate actuator.

Its thesis equations live in :mod:`ecuboost.numeric`; closed-loop runs in :mod:`ecuboost.sim`.
"""

from ecuboost.plant.conditions import Conditions
from ecuboost.plant.layout import OUTPUT_NAMES
from ecuboost.plant.parameters import PlantParameters, default_plant_path, load_plant_parameters
from ecuboost.plant.stepper import Plant

__all__ = ["Conditions", "OUTPUT_NAMES", "Plant", "PlantParameters", "default_plant_path", "load_plant_parameters"]
