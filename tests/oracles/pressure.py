"""Oracles of the actuator-pressure effects: transport_delay, actuator_hysteresis, pressure_map_shape."""

from ecuboost.analysis.effects import pressure
from oracles import Oracle


class TransportDelay(Oracle):
    """What the tests hide of ``transport_delay`` and how close an estimate must come."""

    name = pressure.TransportDelay.name

    def draw_signed(self, rng, sign, nominal):
        """Nominal delay changed by 0.05-0.2 s either way (not below 0)."""
        return {"delay_s": max(0.0, nominal.delay_s + sign * rng.uniform(0.05, 0.2))}

    def plant_knobs(self, parameters):
        """actuator.delay_s."""
        return {"actuator.delay_s": parameters["delay_s"]}

    def matches(self, truth, parameters, fs_hz):
        """Delay within max(0.01 s, one sample)."""
        return abs(parameters["delay_s"] - truth["delay_s"]) <= max(0.01, 1.0 / fs_hz)


class ActuatorHysteresis(Oracle):
    """What the tests hide of ``actuator_hysteresis`` and how close an estimate must come."""

    name = pressure.ActuatorHysteresis.name

    def draw_signed(self, rng, sign, nominal):
        """A play of 4-12 % duty."""
        return {"hysteresis_pct": rng.uniform(4.0, 12.0)}

    def plant_knobs(self, parameters):
        """actuator.hysteresis_pct."""
        return {"actuator.hysteresis_pct": parameters["hysteresis_pct"]}

    def matches(self, truth, parameters, fs_hz):
        """Width within 1 % duty."""
        return abs(parameters["hysteresis_pct"] - truth["hysteresis_pct"]) <= 1.0


class PressureMapShape(Oracle):
    """What the tests hide of ``pressure_map_shape`` and how close an estimate must come."""

    name = pressure.PressureMapShape.name

    def draw_signed(self, rng, sign, nominal):
        """Linear, or quadratic with a plateau of 4-10 % duty, in equal shares."""
        if rng.random() < 0.5:
            return {"shape": "linear"}
        return {"shape": "quadratic_plateau", "plateau_pct": rng.uniform(4.0, 10.0)}

    def plant_knobs(self, parameters):
        """actuator.pressure_shape (and actuator.plateau_pct)."""
        out = {"actuator.pressure_shape": parameters["shape"]}
        if "plateau_pct" in parameters:
            out["actuator.plateau_pct"] = parameters["plateau_pct"]
        return out

    def matches(self, truth, parameters, fs_hz):
        """Same shape; a plateau within 1 % duty."""
        if parameters["shape"] != truth["shape"]:
            return False
        return truth["shape"] != "quadratic_plateau" or abs(parameters["plateau_pct"] - truth["plateau_pct"]) <= 1.0
