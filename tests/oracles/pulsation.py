"""Oracle of the aliased_pulsation effect."""

import numpy as np

from ecuboost.analysis.effects import pulsation
from oracles import Oracle


class AliasedPulsation(Oracle):
    """What the tests hide of ``aliased_pulsation`` and how close an estimate must come."""

    name = pulsation.AliasedPulsation.name

    def draw_signed(self, rng, sign, nominal):
        """Amplitude 2-5 signal units at a random phase."""
        return {"amplitude": rng.uniform(2.0, 5.0), "phase": rng.uniform(0.0, 2.0 * np.pi)}

    def plant_knobs(self, parameters):
        """sensor.pulsation_kPa (the plant's pulsation is on p_ic)."""
        return {"sensor.pulsation_kPa": parameters["amplitude"]}

    def matches(self, truth, parameters, fs_hz):
        """Amplitude before the sensor lag within 15 %; apparent frequency N/30 folded into 0..fs/2."""
        folded = parameters["true_hz"] % fs_hz
        return (abs(parameters["amplitude_before_lag"] - truth["amplitude"]) <= 0.15 * truth["amplitude"]
                and abs(parameters["apparent_hz"] - min(folded, fs_hz - folded)) < 1e-9)
