"""Tolerances of the hidden-effect tests: whether an estimated effect matches the hidden truth."""

import numpy as np
from scipy.signal import step



def step_gap(T_s, beta, T_true, beta_true):
    """Largest difference of the unit-step responses of two eq 2.6 models (scipy), over 10 true time constants."""
    t = np.linspace(0.0, 10.0 * T_true, 2000)
    _, y = step(([beta * T_s, 1.0], [T_s * T_s, 2.0 * T_s, 1.0]), T=t)
    _, y_true = step(([beta_true * T_true, 1.0], [T_true * T_true, 2.0 * T_true, 1.0]), T=t)
    return float(np.max(np.abs(y - y_true)))


def parameter_ok(name, truth, p, fs_hz):
    """Whether the estimated parameters ``p`` of effect ``name`` match the hidden ``truth`` within the stated tolerance."""
    if name == "transport_delay":
        return abs(p["delay_s"] - truth["delay_s"]) <= max(0.01, 1.0 / fs_hz)
    if name == "position_dynamics":
        return step_gap(p["T_s"], p["beta"], truth["T_s"], truth["beta"]) <= 0.05
    if name == "pressure_map_shape":
        if p["shape"] != truth["shape"]:
            return False
        return truth["shape"] != "quadratic_plateau" or abs(p["plateau_pct"] - truth["plateau_pct"]) <= 1.0
    if name == "actuator_hysteresis":
        return abs(p["width_pct"] - truth["width_pct"]) <= 1.0
    if name == "gain_error":
        return abs(p["ratio"] - truth["ratio"]) <= 0.03
    if name == "aliased_pulsation":
        amplitude = p.get("before_sensor_lag", p["amplitude"])
        return (abs(amplitude - truth["amplitude_kPa"]) <= 0.15 * truth["amplitude_kPa"]
                and abs(p["apparent_hz"] - abs(p["true_hz"] - fs_hz * round(p["true_hz"] / fs_hz))) < 1e-9)
    if name == "sensor_bias":
        return abs(p["bias_kPa"] - truth["bias_kPa"]) <= 0.3
    if name == "sensor_lag":
        return abs(p["tau_s"] - truth["tau_s"]) <= max(0.01, 1.0 / fs_hz)
    if name == "feedforward_error":
        offsets = {f"{N:.0f}": offset for N, offset in truth["offset_pct"].items()}
        return set(p["error_pct"]) == set(offsets) and all(
            abs(p["error_pct"][N] - offsets[N]) <= 1.0 for N in offsets)
    if name == "parameter_drift":
        return (p["parameter"] == truth["parameter"] and p["signal"] == truth["signal"]
                and abs(p["change_over_record"] - truth["total_kPa"]) <= 0.25 * abs(truth["total_kPa"]))
    raise AssertionError(name)
