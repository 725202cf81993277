"""Oracles of the sensor effects: sensor_bias, sensor_lag (the plant carries them on p_ic)."""

from ecuboost.analysis.effects import sensor
from ecuboost.analysis.effects.sensor import PLANT_KNOBS
from oracles import Oracle


class SensorEffect(Oracle):
    """Oracle of a sensor effect: its hidden parameter set through the p_ic sensor knob."""

    def plant_knobs(self, parameters):
        """The p_ic sensor knob set to the hidden parameter."""
        key, reported = PLANT_KNOBS[self.name]
        return {key: parameters[reported]}


class SensorBias(SensorEffect):
    """What the tests hide of ``sensor_bias`` and how close an estimate must come."""

    name = sensor.SensorBias.name

    def draw_signed(self, rng, sign, nominal):
        """An offset of 1.5-6 signal units either way."""
        return {"bias": sign * rng.uniform(1.5, 6.0)}

    def matches(self, truth, parameters, fs_hz):
        """Offset within 0.3 signal units."""
        return abs(parameters["bias"] - truth["bias"]) <= 0.3


class SensorLag(SensorEffect):
    """What the tests hide of ``sensor_lag`` and how close an estimate must come."""

    name = sensor.SensorLag.name

    def draw_signed(self, rng, sign, nominal):
        """A time constant of 0.05-0.3 s."""
        return {"lag_s": rng.uniform(0.05, 0.3)}

    def matches(self, truth, parameters, fs_hz):
        """Time constant within max(0.01 s, one sample)."""
        return abs(parameters["lag_s"] - truth["lag_s"]) <= max(0.01, 1.0 / fs_hz)
