"""Effects on the actuator pressure p_wg: transport_delay, actuator_hysteresis, pressure_map_shape."""

from functools import partial

import numpy as np

from ecuboost.analysis.effects import Effect, Finding, grid_sse, refine_minimum, register, training_sse
from ecuboost.numeric import SHAPES

MAX_DELAY_S = 0.5
MAX_HYSTERESIS_PCT = 16.0
MAX_PLATEAU_PCT = 20.0
PROFILE_STEP_S = 0.04
"""Delays (s) apart at which a short record's delay refits the map's limits before its grid search."""
PROFILE_TOLERANCE = 1e-4
"""Relative tolerance of the map's limits refitted at every delay tried: the delay's grid compares training errors,
which this leaves within about 1e-4 of their least value."""
PLAY_STARTS = (-1.0, 0.0, 1.0)
"""Starts of the hysteresis play tried on the grid (Model.play_start): the duty had fallen to its first value, the
middle, it had risen."""


@register
class TransportDelay(Effect):
    """Delay (s) between duty and actuator pressure (section 2.6.1)."""

    name = "transport_delay"
    on_fallback = True
    signals = ("p_wg",)

    def knob(self, signal):
        """actuator.delay_s carries delay_s."""
        return "actuator.delay_s", "delay_s"

    def estimate(self, sub, model):
        """Delay (s) of least training error on a one-sample grid, refined by a parabola; u_max refitted.

        On a short record the map's limits, which would hold the old delay, are refitted every PROFILE_STEP_S first.
        """
        d = sub.data
        grid = np.arange(0.0, MAX_DELAY_S + 1e-9, 1.0 / d.fs_hz)
        start, fit = model, sub.fit_free
        if sub.scheme.refit:
            fit = partial(fit_limits, sub)
            profiled = [model]
            for lag in np.arange(0.0, MAX_DELAY_S + 1e-9, PROFILE_STEP_S):  # each from its neighbour's limits
                profiled.append(fit(profiled[-1].replace(delay_s=lag)))
            profiled = profiled[1:]
            start = min(profiled, key=lambda m: training_sse(sub, sub.predict(m)))
        sse = grid_sse(lambda lag: training_sse(sub, sub.predict(start.replace(delay_s=lag))), grid)
        delay_s = max(0.0, refine_minimum(grid, sse))
        after = fit(start.replace(delay_s=delay_s))
        at_current = training_sse(sub, sub.predict(model))
        nominal = sub.nominal.delay_s
        evidence = {"nominal_delay_s": nominal, "sse_current_over_best": at_current / max(min(sse), 1e-12)}
        large = abs(delay_s - nominal) >= max(1.0 / d.fs_hz, 0.01)  # a change under one sample is not resolved
        return Finding(self.name, sub.signal, {"delay_s": delay_s}, after, evidence, large)

    def change(self, model, parameters, cols):
        """Model with transport delay delay_s (s)."""
        return model.replace(delay_s=parameters["delay_s"])


def rising_falling(sub, model):
    """Mean p_wg residual (kPa) while duty last rose minus while it last fell."""
    u = sub.data["wg_dc"]
    step = np.diff(u, prepend=u[0])
    direction = np.sign(step)
    idx = np.where(direction != 0, np.arange(u.size), 0)
    direction = direction[np.maximum.accumulate(idx)]
    r = sub.residual(model)
    active = sub.train & (u > model.u_min) & (u < model.u_max)
    up, down = active & (direction > 0), active & (direction < 0)
    if not up.any() or not down.any():
        return 0.0
    return float(r[up].mean() - r[down].mean())


@register
class ActuatorHysteresis(Effect):
    """Play of total width hysteresis_pct (% duty) between duty and solenoid."""

    name = "actuator_hysteresis"
    on_fallback = True
    signals = ("p_wg",)

    def knob(self, signal):
        """actuator.hysteresis_pct carries hysteresis_pct."""
        return "actuator.hysteresis_pct", "hysteresis_pct"

    def estimate(self, sub, model):
        """Width (% duty) of least training error on a grid, then fitted with its start and the map's limits."""
        grid = np.arange(0.0, MAX_HYSTERESIS_PCT + 1e-9, 0.5)
        starts = {}

        def best_start(w):
            """Training sse of width w (% duty) at its best start."""
            sse = [training_sse(sub, sub.predict(model.replace(hysteresis_pct=w, play_start=s))) for s in PLAY_STARTS]
            starts[w] = PLAY_STARTS[int(np.argmin(sse))]
            return min(sse)

        sse = grid_sse(best_start, grid)
        width0 = max(0.0, refine_minimum(grid, sse))
        start0 = starts[float(grid[int(np.argmin(sse))])]
        names, x0, lower, upper = map_fields(model)
        after = sub.fit(model.replace(hysteresis_pct=width0, play_start=start0), ("hysteresis_pct", "play_start") + names,
                        [width0, start0] + x0, [0.0, -1.0] + lower, [2.0 * MAX_HYSTERESIS_PCT, 1.0] + upper)
        width = after.hysteresis_pct
        evidence = {"rising_minus_falling_kPa": rising_falling(sub, model), "play_start": after.play_start}
        large = abs(width - sub.nominal.hysteresis_pct) >= 1.0
        return Finding(self.name, sub.signal, {"hysteresis_pct": width}, after, evidence, large)

    def change(self, model, parameters, cols):
        """Model with play width hysteresis_pct (% duty)."""
        return model.replace(hysteresis_pct=parameters["hysteresis_pct"])


def map_fields(model):
    """(names, start, lower, upper) of the map's fitted limits (%)."""
    u_max = (("u_max",), [model.u_max], [model.u_min + model.plateau_pct + 5.0], [100.0])
    if model.shape == "linear":
        return ("u_min",) + u_max[0], [model.u_min] + u_max[1], [0.0] + u_max[2], [40.0] + u_max[3]
    if model.shape == "quadratic_plateau":
        return ("plateau_pct",) + u_max[0], [model.plateau_pct] + u_max[1], [0.0] + u_max[2], [50.0] + u_max[3]
    return u_max


def fit_limits(sub, model):
    """``model`` with the free parameters and the map's limits refitted."""
    names, x0, lower, upper = (list(v) for v in map_fields(model))
    for name, start, lo, hi in zip(*sub.free_parameters(model)):
        if name not in names:
            names.append(name), x0.append(start), lower.append(lo), upper.append(hi)
    return sub.fit(model, tuple(names), x0, lower, upper, PROFILE_TOLERANCE)


def play_fields(model):
    """(names, start, lower, upper) of the play's width (% duty) and start, if any."""
    if model.hysteresis_pct <= 0.0:
        return (), [], [], []
    return (("hysteresis_pct", "play_start"), [model.hysteresis_pct, model.play_start], [0.0, -1.0],
            [2.0 * MAX_HYSTERESIS_PCT, 1.0])


@register
class PressureMapShape(Effect):
    """Another duty -> pressure map: linear eq 2.4, quadratic eq 2.5 or quadratic with a plateau."""

    name = "pressure_map_shape"
    signals = ("p_wg",)

    def knob(self, signal):
        """actuator.pressure_shape carries the shape."""
        return "actuator.pressure_shape", "shape"

    def estimate(self, sub, model):
        """Every shape refitted on the training split with the play; the best kept."""
        play = play_fields(model)
        best = None
        for shape in SHAPES:
            trial = model.replace(shape=shape, plateau_pct=0.0)
            if shape == "linear":
                fitted = sub.fit(trial, ("u_min", "u_max") + play[0], [model.u_min, model.u_max] + play[1],
                                 [0.0, 40.0] + play[2], [40.0, 100.0] + play[3])
            elif shape == "quadratic_plateau":
                grid = np.arange(0.0, MAX_PLATEAU_PCT + 1e-9, 0.5)
                sse = grid_sse(lambda w: training_sse(sub, sub.predict(trial.replace(plateau_pct=w))), grid)
                start = trial.replace(plateau_pct=float(grid[int(np.argmin(sse))]))
                fitted = sub.fit(start, ("plateau_pct", "u_max") + play[0], [start.plateau_pct, model.u_max] + play[1],
                                 [0.0, 50.0] + play[2], [40.0, 100.0] + play[3])
            else:
                fitted = sub.fit(trial, ("u_max",) + play[0], [model.u_max] + play[1], [40.0] + play[2],
                                 [100.0] + play[3])
            sse = training_sse(sub, sub.predict(fitted))
            if best is None or sse < best[0]:
                best = (sse, shape, fitted)
        _, shape, after = best
        nominal = sub.nominal
        parameters = {"shape": shape}
        large = shape != nominal.shape
        if shape == "quadratic_plateau":
            parameters["plateau_pct"] = after.plateau_pct
            large = abs(after.plateau_pct - (nominal.plateau_pct if nominal.shape == shape else 0.0)) >= 1.0
        evidence = {"nominal_shape": nominal.shape, "u_min_pct": after.u_min, "u_max_pct": after.u_max}
        return Finding(self.name, sub.signal, parameters, after, evidence, large)

    def change(self, model, parameters, cols):
        """Model with map ``shape`` and plateau_pct (%)."""
        return model.with_shape(parameters["shape"], parameters.get("plateau_pct", 0.0))
