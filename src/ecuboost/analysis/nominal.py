"""The nominal actuator model the analysis starts from: the plant parameter file's actuator values.

An analysis model is a plain dict: map shape and its u_min, u_max (%), alpha, plateau_pct (%),
delay_s (s), hysteresis_pct (% duty), gain_ratio, dp0_kPa (opening-pressure offset, kPa), the
Table 2.1 arrays (pos_N rpm, pos_k %/kPa, pos_p0 kPa), the eq 2.6 arrays (dyn_N rpm, dyn_T s, dyn_beta)
and optional drift / pulsation terms added by supported effects.
"""

import numpy as np

from ecuboost.plant import load_plant_parameters


def shape_limits(values, shape):
    """(u_min, u_max) in % of the map ``shape`` from plant parameter values ('section.key' -> value)."""
    prefix = "linear" if shape == "linear" else "quadratic"
    return float(values[f"actuator.{prefix}_u_min_pct"]), float(values[f"actuator.{prefix}_u_max_pct"])


def nominal_model(plant_params=None) -> dict:
    """Analysis model dict holding the actuator values of ``plant_params`` (default: the shipped file)."""
    values = (plant_params or load_plant_parameters()).values
    shape = values["actuator.pressure_shape"]
    u_min, u_max = shape_limits(values, shape)
    return {
        "shape": shape,
        "u_min": u_min,
        "u_max": u_max,
        "alpha": float(values["actuator.quadratic_alpha"]),
        "plateau_pct": float(values["actuator.plateau_pct"]) if shape == "quadratic_plateau" else 0.0,
        "delay_s": float(values["actuator.delay_s"]),
        "hysteresis_pct": float(values["actuator.hysteresis_pct"]),
        "gain_ratio": float(values["actuator.gain_ratio"]),
        "dp0_kPa": 0.0,
        "pos_N": np.array(values["actuator.position_N_rpm"], dtype=float),
        "pos_k": np.array(values["actuator.position_k_pct_per_kPa"], dtype=float),
        "pos_p0": np.array(values["actuator.position_p0_kPa"], dtype=float),
        "dyn_N": np.array(values["actuator.dynamics_N_rpm"], dtype=float),
        "dyn_T": np.array(values["actuator.dynamics_T_s"], dtype=float),
        "dyn_beta": np.array(values["actuator.dynamics_beta"], dtype=float),
        "drift": None,
        "pulsation_ab": None,
        "p_wg_pulsation_ab": None,
        "p_ic_bias_kPa": float(values["sensor.p_ic_bias_kPa"]),
        "p_ic_lag_s": float(values["sensor.p_ic_lag_s"]),
        "p_ic_pulsation_ab": None,
    }


def with_dynamics(params, T_s, beta):
    """Copy of ``params`` with speed-independent position dynamics T_s (s), beta."""
    return dict(params, dyn_N=np.array([0.0]), dyn_T=np.array([float(T_s)]), dyn_beta=np.array([float(beta)]))


def to_plant_overrides(params) -> dict:
    """Plant-file overrides ('section.key' -> value) of the whole analysis model ``params`` (actuator and sensor)."""
    return dict(actuator_overrides(params), **{
        "sensor.p_ic_bias_kPa": float(params["p_ic_bias_kPa"]),
        "sensor.p_ic_lag_s": float(params["p_ic_lag_s"]),
        "sensor.pulsation_kPa": float(params.get("p_ic_pulsation_kPa", 0.0)),
    })


def actuator_overrides(params) -> dict:
    """Plant-file overrides ('section.key' -> value) that make the plant run the actuator of model ``params``."""
    prefix = "linear" if params["shape"] == "linear" else "quadratic"
    dyn_N = params["dyn_N"]
    if dyn_N.size == 1:
        dyn_N = np.array([1000.0, 7000.0])
        T = [float(params["dyn_T"][0])] * 2
        beta = [float(params["dyn_beta"][0])] * 2
    else:
        T, beta = [float(v) for v in params["dyn_T"]], [float(v) for v in params["dyn_beta"]]
    out = {
        "actuator.pressure_shape": params["shape"],
        f"actuator.{prefix}_u_min_pct": float(params["u_min"]),
        f"actuator.{prefix}_u_max_pct": float(params["u_max"]),
        "actuator.delay_s": float(params["delay_s"]),
        "actuator.hysteresis_pct": float(params["hysteresis_pct"]),
        "actuator.gain_ratio": float(params["gain_ratio"]),
        "actuator.position_p0_kPa": [float(v) for v in params["pos_p0"] + params["dp0_kPa"]],
        "actuator.dynamics_N_rpm": [float(v) for v in dyn_N],
        "actuator.dynamics_T_s": T,
        "actuator.dynamics_beta": beta,
    }
    if params["shape"] == "quadratic_plateau":
        out["actuator.plateau_pct"] = float(params["plateau_pct"])
    return out
