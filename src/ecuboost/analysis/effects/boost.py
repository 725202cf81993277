"""Effects on the measured boost pressure p_ic: sensor_bias and sensor_lag (the plant's p_ic sensor knobs)."""

import numpy as np

from ecuboost.analysis.compare import pulsation_term, sensor_lag as lag
from ecuboost.analysis.effects import Finding, refine_minimum, training_sse

MAX_LAG_S = 0.6


def sensor_bias(sub, params):
    """Constant offset (kPa) of the p_ic sensor: least squares (the mean training residual without bias)."""
    d = sub.data
    base = dict(params, p_ic_bias_kPa=0.0)
    unbiased = sub.predict(base)
    unit = lag(d["t"], np.ones(len(d)), params["p_ic_lag_s"])
    r, u = (d["p_ic"] - unbiased)[sub.train], unit[sub.train]
    bias = float(np.sum(r * u) / np.sum(u * u))
    after = dict(params, p_ic_bias_kPa=bias)
    large = abs(bias - sub.nominal["p_ic_bias_kPa"]) >= 0.3
    return Finding("sensor_bias", sub.signal, {"bias_kPa": bias}, after, {"nominal_bias_kPa": sub.nominal["p_ic_bias_kPa"]},
                   large)


def sensor_lag(sub, params):
    """Time constant (s) of a first-order p_ic sensor lag, least squares over a grid then a parabola."""
    d = sub.data
    raw = sub.simulate(params) + params["p_ic_bias_kPa"]
    pulse = pulsation_term(d, params["p_ic_pulsation_ab"])
    grid = np.arange(0.0, MAX_LAG_S + 1e-9, 0.01)
    sse = [training_sse(sub, lag(d["t"], raw, tau) + pulse) for tau in grid]
    tau = max(0.0, refine_minimum(grid, sse))
    after = dict(params, p_ic_lag_s=tau)
    nominal = sub.nominal["p_ic_lag_s"]
    large = abs(tau - nominal) >= max(0.5 / d.fs_hz, 0.01)
    return Finding("sensor_lag", sub.signal, {"tau_s": tau}, after, {"nominal_tau_s": nominal}, large)
