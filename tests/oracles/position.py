"""Oracles of the position effects: position_dynamics (judged by its step response), gain_error, parameter_drift."""

import numpy as np

from ecuboost.analysis.effects import position
from ecuboost.plant import load_plant_parameters
from oracles import Oracle


def step_response(t_s, T_s, beta, slow_share, slow_T_s):
    """Unit-step response (scipy) of (1 - w)(beta T s + 1)/(T s + 1)^2 + w/(T_slow s + 1) over t_s (s)."""
    from scipy.signal import step  # imported here: scipy.signal takes long to load and only the tests compare steps

    fast_den = [T_s * T_s, 2.0 * T_s, 1.0]
    num = np.polyadd((1.0 - slow_share) * np.polymul([beta * T_s, 1.0], [slow_T_s, 1.0]),
                     slow_share * np.asarray(fast_den))
    return step((num, np.polymul(fast_den, [slow_T_s, 1.0])), T=t_s)[1]


def directed_slow_T(dynamics, key):
    """The slow mode's time constant (s) on a step of ``key`` (T_open_s, T_close_s): its own where it acts."""
    way = "opening" if key == "T_open_s" else "closing"
    return dynamics["slow_T_s"] if dynamics.get("slow_direction", "both") in (way, "both") else dynamics[key]


def step_gap(estimate, truth):
    """Largest gap of the opening and closing unit-step responses, over 10 of the truth's slowest time constants."""
    gaps = []
    for key in ("T_open_s", "T_close_s"):
        horizon = 10.0 * max(truth[key], directed_slow_T(truth, key) if truth["slow_share"] > 0 else 0.0)
        t = np.linspace(0.0, horizon, 4000)
        y = step_response(t, estimate[key], estimate["beta"], estimate["slow_share"], directed_slow_T(estimate, key))
        y_true = step_response(t, truth[key], truth["beta"], truth["slow_share"], directed_slow_T(truth, key))
        gaps.append(float(np.max(np.abs(y - y_true))))
    return max(gaps)


class PositionDynamics(Oracle):
    """What the tests hide of ``position_dynamics`` and how close an estimate must come."""

    name = position.PositionDynamics.name

    def draw(self, rng, nominal, kind="symmetric"):
        """Hidden dynamics of ``kind``: symmetric (draw_signed), asymmetric (closing 2-3.5 times slower or faster
        than opening, opening 0.6-1.4 times nominal) or slow_mode (nominal fast dynamics, 15-35 % of the position
        following a mode of 0.8-3 s)."""
        if kind == "symmetric":
            return super().draw(rng, nominal)
        T_nom, beta_nom = float(np.median(nominal.dyn_T)), float(np.median(nominal.dyn_beta))
        if kind == "asymmetric":
            T_open = T_nom * rng.uniform(0.6, 1.4)
            ratio = rng.uniform(2.0, 3.5)
            T_close = T_open * (ratio if rng.random() < 0.5 else 1.0 / ratio)
            return {"T_open_s": T_open, "T_close_s": T_close, "beta": beta_nom, "slow_share": 0.0, "slow_T_s": 1.0}
        return {"T_open_s": T_nom, "T_close_s": T_nom, "beta": beta_nom, "slow_share": rng.uniform(0.15, 0.35),
                "slow_T_s": rng.uniform(0.8, 3.0)}

    def draw_signed(self, rng, sign, nominal):
        """Symmetric: T_s 0.4-0.65 or 1.6-2.5 times nominal, beta 0.5-1.2 away from nominal (at least 0.8)."""
        T_nom, beta_nom = float(np.median(nominal.dyn_T)), float(np.median(nominal.dyn_beta))
        factor = rng.uniform(0.4, 0.65) if sign < 0 else rng.uniform(1.6, 2.5)
        beta = max(0.8, beta_nom + float(rng.choice((-1.0, 1.0))) * rng.uniform(0.5, 1.2))
        return {"T_open_s": T_nom * factor, "T_close_s": T_nom * factor, "beta": beta, "slow_share": 0.0,
                "slow_T_s": 1.0}

    def plant_knobs(self, parameters):
        """actuator.dynamics_T_s (opening) and actuator.dynamics_beta, the same at every speed of the shipped plant
        file, actuator.dynamics_close_ratio (closing over opening) and the slow mode's actuator.slow_share,
        actuator.slow_T_s and, where the parameters name it, actuator.slow_direction."""
        n = len(load_plant_parameters().values["actuator.dynamics_N_rpm"])
        return {"actuator.dynamics_T_s": [parameters["T_open_s"]] * n,
                "actuator.dynamics_beta": [parameters["beta"]] * n,
                "actuator.dynamics_close_ratio": parameters["T_close_s"] / parameters["T_open_s"],
                "actuator.slow_share": parameters["slow_share"], "actuator.slow_T_s": parameters["slow_T_s"],
                **({"actuator.slow_direction": parameters["slow_direction"]} if "slow_direction" in parameters else {})}

    def matches(self, truth, parameters, fs_hz):
        """Slow mode found exactly when hidden; opening and closing unit-step responses (scipy) of the estimated and
        true dynamics within 5 % of the step (T and beta trade off)."""
        if (parameters["slow_share"] > 0) != (truth["slow_share"] > 0):
            return False
        return step_gap(parameters, truth) <= 0.05


class GainError(Oracle):
    """What the tests hide of ``gain_error`` and how close an estimate must come."""

    name = position.GainError.name

    def draw(self, rng, nominal, signal="wg_pos"):
        """A position gain 15-35 % off, or (``signal`` p_ic, p_im) a boost gain 8-20 % off, either way."""
        if signal == "wg_pos":
            return super().draw(rng, nominal)
        return {"gain_ratio": 1.0 + float(rng.choice((-1.0, 1.0))) * rng.uniform(0.08, 0.2), "sensor": signal}

    def draw_signed(self, rng, sign, nominal):
        """A position gain 15-35 % off either way."""
        return {"gain_ratio": 1.0 + sign * rng.uniform(0.15, 0.35)}

    def plant_knobs(self, parameters):
        """actuator.gain_ratio (a boost gain has no plant knob)."""
        if parameters.get("sensor", "wg_pos") != "wg_pos":
            raise ValueError("a boost gain error has no plant knob")
        return {"actuator.gain_ratio": parameters["gain_ratio"]}

    def matches(self, truth, parameters, fs_hz):
        """Ratio within 0.03."""
        return abs(parameters["gain_ratio"] - truth["gain_ratio"]) <= 0.03


class ParameterDrift(Oracle):
    """What the tests hide of ``parameter_drift`` and how close an estimate must come."""

    name = position.ParameterDrift.name

    def draw(self, rng, nominal, signals=("t",)):
        """A drift of p0 by 5-10 kPa or of k by 0.12-0.25 either way over the range of one of ``signals``."""
        sign = float(rng.choice((-1.0, 1.0)))
        if len(signals) == 1:
            return {"parameter": "p0", "signal": signals[0], "change_over_record": sign * rng.uniform(5.0, 10.0)}
        signal = str(rng.choice(signals))
        if rng.random() < 0.5:
            return {"parameter": "k", "signal": signal, "change_over_record": sign * rng.uniform(0.12, 0.25)}
        return {"parameter": "p0", "signal": signal, "change_over_record": sign * rng.uniform(5.0, 10.0)}

    def matches(self, truth, parameters, fs_hz):
        """Parameter and signal right, change within 25 %."""
        return (parameters["parameter"] == truth["parameter"] and parameters["signal"] == truth["signal"]
                and abs(parameters["change_over_record"] - truth["change_over_record"])
                <= 0.25 * abs(truth["change_over_record"]))
