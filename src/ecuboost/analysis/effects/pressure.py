"""Effects on the actuator pressure p_wg: transport_delay, actuator_hysteresis, pressure_map_shape."""

import numpy as np

from ecuboost.analysis import model
from ecuboost.analysis.compare import predict_pressure, pulsation_term
from ecuboost.analysis.effects import Finding, refine_minimum, training_sse
from ecuboost.numeric import SHAPES

MAX_DELAY_S = 0.5
MAX_WIDTH_PCT = 16.0
MAX_PLATEAU_PCT = 20.0


def transport_delay(sub, params):
    """Delay (s) between duty and actuator pressure (section 2.6.1), least squares over a grid of lags."""
    d = sub.data
    raw = predict_pressure(dict(params, delay_s=0.0, p_wg_pulsation_ab=None), d)
    raw_pulse = pulsation_term(d, params["p_wg_pulsation_ab"])
    grid = np.arange(0.0, MAX_DELAY_S + 1e-9, 1.0 / d.fs_hz)
    sse = [training_sse(sub, model.delayed(d["t"], raw, lag) + raw_pulse) for lag in grid]
    delay_s = max(0.0, refine_minimum(grid, sse))
    after = sub.fit_free(dict(params, delay_s=delay_s))
    at_nominal = training_sse(sub, model.delayed(d["t"], raw, params["delay_s"]) + raw_pulse)
    nominal = sub.nominal["delay_s"]
    evidence = {"nominal_delay_s": nominal, "sse_current_over_best": at_nominal / max(min(sse), 1e-12)}
    large = abs(delay_s - nominal) >= max(0.5 / d.fs_hz, 0.01)
    return Finding("transport_delay", sub.signal, {"delay_s": delay_s}, after, evidence, large)


def rising_falling(sub, params):
    """Mean residual (kPa) of p_wg while duty last moved up minus while it last moved down."""
    u = sub.data["wg_dc"]
    step = np.diff(u, prepend=u[0])
    direction = np.sign(step)
    idx = np.where(direction != 0, np.arange(u.size), 0)
    direction = direction[np.maximum.accumulate(idx)]
    r = sub.residual(params)
    active = sub.train & (u > params["u_min"]) & (u < params["u_max"])
    up, down = active & (direction > 0), active & (direction < 0)
    if not up.any() or not down.any():
        return 0.0
    return float(r[up].mean() - r[down].mean())


def actuator_hysteresis(sub, params):
    """Play width (% duty) between ECU duty and solenoid: best of a grid, then least squares with u_max."""
    grid = np.arange(0.0, MAX_WIDTH_PCT + 1e-9, 0.5)
    sse = [training_sse(sub, predict_pressure(dict(params, hysteresis_pct=w), sub.data)) for w in grid]
    start = max(0.0, refine_minimum(grid, sse))
    after = sub.fit(dict(params, hysteresis_pct=start), ("hysteresis_pct", "u_max"), [start, params["u_max"]],
                    [0.0, params["u_min"] + params["plateau_pct"] + 5.0], [2.0 * MAX_WIDTH_PCT, 100.0])
    width = after["hysteresis_pct"]
    evidence = {"rising_minus_falling_kPa": rising_falling(sub, params)}
    large = abs(width - sub.nominal["hysteresis_pct"]) >= 1.0
    return Finding("actuator_hysteresis", sub.signal, {"width_pct": width}, after, evidence, large)


def pressure_map_shape(sub, params):
    """Best other map shape (linear eq 2.4, quadratic eq 2.5, quadratic_plateau) refitted on the training split."""
    best = None
    for shape in SHAPES:
        trial = dict(params, shape=shape, plateau_pct=0.0)
        if shape == "linear":
            fitted = sub.fit(trial, ("u_min", "u_max"), [params["u_min"], params["u_max"]], [0.0, 40.0],
                             [40.0, 100.0])
        elif shape == "quadratic_plateau":
            grid = np.arange(0.0, MAX_PLATEAU_PCT + 1e-9, 0.5)
            sse = [training_sse(sub, predict_pressure(dict(trial, plateau_pct=w), sub.data)) for w in grid]
            start = dict(trial, plateau_pct=float(grid[int(np.argmin(sse))]))
            fitted = sub.fit(start, ("plateau_pct", "u_max"), [start["plateau_pct"], params["u_max"]], [0.0, 50.0],
                             [40.0, 100.0])
        else:
            fitted = sub.fit(trial, ("u_max",), [params["u_max"]], [40.0], [100.0])
        sse = training_sse(sub, predict_pressure(fitted, sub.data))
        if best is None or sse < best[0]:
            best = (sse, shape, fitted)
    _, shape, after = best
    nominal = sub.nominal
    parameters = {"shape": shape}
    large = shape != nominal["shape"]
    if shape == "quadratic_plateau":
        parameters["plateau_pct"] = after["plateau_pct"]
        large = abs(after["plateau_pct"] - (nominal["plateau_pct"] if nominal["shape"] == shape else 0.0)) >= 1.0
    evidence = {"nominal_shape": nominal["shape"], "u_min_pct": after["u_min"], "u_max_pct": after["u_max"]}
    return Finding("pressure_map_shape", sub.signal, parameters, after, evidence, large)
