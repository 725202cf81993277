"""Analysis model: submodel actuator and sensor values, to and from plant keys.
"""

import copy
from dataclasses import dataclass, field, fields, replace
from types import MappingProxyType

import numpy as np

from ecuboost.plant import load_plant_parameters


@dataclass(frozen=True, eq=False)
class Sensor:
    """Sensor terms: gain ratio, bias, pulsation (signal units), lag (s)."""

    gain: float = 1.0
    """Measured over modelled rise above the reference (p_amb for a boost pressure)."""
    bias: float = 0.0
    lag_s: float = 0.0
    pulsation: tuple = None
    """(a, b) per sample of a*sin + b*cos at the N/30 Hz crank phase, or None."""
    pulsation_amplitude: float = 0.0
    """Pulsation amplitude before the lag (signal units), as the plant knob takes it."""


@dataclass(frozen=True)
class Drift:
    """'p0' (kPa) or 'k' (ratio) linear in a slow signal."""

    parameter: str
    signal: str
    center: float
    slope: float
    """Change per signal unit (kPa or ratio)."""


@dataclass(frozen=True, eq=False)
class Model:
    """Map, delay, hysteresis, positions (Table 2.1, eq 2.6), drift, sensors, feedforward."""

    shape: str
    u_min: float
    u_max: float
    alpha: float
    plateau_pct: float
    delay_s: float
    hysteresis_pct: float
    gain_ratio: float
    dp0_kPa: float
    pos_N: np.ndarray
    pos_k: np.ndarray
    pos_p0: np.ndarray
    dyn_N: np.ndarray
    dyn_T: np.ndarray
    dyn_beta: np.ndarray
    drift: Drift = None
    play_start: float = 0.0
    """Play at the first sample, -1 (duty fell) to +1 (rose): held duty u[0] - play_start * hysteresis_pct / 2."""
    close_ratio: float = 1.0
    """Closing over opening time constant of the position dynamics."""
    slow_share: float = 0.0
    """Share of the position in a slow first-order mode (slow_T_s s); 0 = none."""
    slow_T_s: float = 1.0
    slow_direction: str = "both"
    """Where the slow mode acts: both, closing or opening."""
    sensors: MappingProxyType = field(default_factory=lambda: MappingProxyType({}))
    """signal -> Sensor; a signal without one is measured as is."""
    feeds: MappingProxyType = field(default_factory=lambda: MappingProxyType({}))
    """Feeding pressure (p_ac, p_bc) -> Sensor, taken off the logged one before the map."""
    supply_scale: float = None
    """Factor on the simulated p_ac's rise above p_amb where neither p_ac nor boost is logged; None: as is."""
    ff_correction: np.ndarray = None
    """Duty (%) added per feedforward node (N rows, p_ref columns), or None."""

    def replace(self, **changes) -> "Model":
        """Shallow copy with fields changed (faster than dataclasses.replace)."""
        unknown = set(changes) - MODEL_FIELDS
        if unknown:
            raise TypeError(f"Model has no field {', '.join(sorted(unknown))}")
        out = copy.copy(self)
        for name, value in changes.items():
            object.__setattr__(out, name, value)
        return out

    def sensor(self, signal) -> Sensor:
        return self.sensors.get(signal, Sensor())

    def with_sensor(self, signal, **changes) -> "Model":
        """Copy with ``signal``'s terms."""
        sensors = dict(self.sensors)
        sensors[signal] = replace(self.sensor(signal), **changes)
        return replace(self, sensors=MappingProxyType(sensors))

    def with_dynamics(self, T_s, beta) -> "Model":
        """Copy with T_s (s), beta."""
        return replace(self, dyn_N=np.array([0.0]), dyn_T=np.array([float(T_s)]), dyn_beta=np.array([float(beta)]))

    def with_shape(self, shape, plateau_pct=0.0, plant_params=None) -> "Model":
        """Copy with map ``shape`` (plant-file limits), plateau_pct (%)."""
        u_min, u_max = shape_limits((plant_params or load_plant_parameters()).values, shape)
        return replace(self, shape=shape, u_min=u_min, u_max=u_max, plateau_pct=float(plateau_pct))


MODEL_FIELDS = frozenset(f.name for f in fields(Model))
"""Fields Model.replace may change."""


def shape_limits(values, shape):
    """(u_min, u_max) (%) of map ``shape``."""
    prefix = "linear" if shape == "linear" else "quadratic"
    return float(values[f"actuator.{prefix}_u_min_pct"]), float(values[f"actuator.{prefix}_u_max_pct"])


def nominal_model(plant_params=None) -> Model:
    """Analysis model of ``plant_params`` (default: shipped)."""
    values = (plant_params or load_plant_parameters()).values
    shape = values["actuator.pressure_shape"]
    u_min, u_max = shape_limits(values, shape)
    p_ic = Sensor(bias=float(values["sensor.p_ic_bias_kPa"]), lag_s=float(values["sensor.p_ic_lag_s"]))
    return Model(
        shape=shape, u_min=u_min, u_max=u_max, alpha=float(values["actuator.quadratic_alpha"]),
        plateau_pct=float(values["actuator.plateau_pct"]) if shape == "quadratic_plateau" else 0.0,
        delay_s=float(values["actuator.delay_s"]), hysteresis_pct=float(values["actuator.hysteresis_pct"]),
        gain_ratio=float(values["actuator.gain_ratio"]), dp0_kPa=0.0,
        pos_N=np.array(values["actuator.position_N_rpm"], dtype=float),
        pos_k=np.array(values["actuator.position_k_pct_per_kPa"], dtype=float),
        pos_p0=np.array(values["actuator.position_p0_kPa"], dtype=float),
        dyn_N=np.array(values["actuator.dynamics_N_rpm"], dtype=float),
        dyn_T=np.array(values["actuator.dynamics_T_s"], dtype=float),
        dyn_beta=np.array(values["actuator.dynamics_beta"], dtype=float),
        close_ratio=float(values["actuator.dynamics_close_ratio"]), slow_share=float(values["actuator.slow_share"]),
        slow_T_s=float(values["actuator.slow_T_s"]), slow_direction=str(values["actuator.slow_direction"]),
        sensors=MappingProxyType({"p_ic": p_ic}),
    )


def plant_overrides(model) -> dict:
    """Plant-file overrides of the model."""
    p_ic = model.sensor("p_ic")
    return dict(actuator_overrides(model), **{
        "sensor.p_ic_bias_kPa": float(p_ic.bias),
        "sensor.p_ic_lag_s": float(p_ic.lag_s),
        "sensor.pulsation_kPa": float(p_ic.pulsation_amplitude),
    })


def actuator_overrides(model) -> dict:
    """Plant-file overrides for ``model``'s actuator."""
    prefix = "linear" if model.shape == "linear" else "quadratic"
    dyn_N = model.dyn_N
    if dyn_N.size == 1:
        dyn_N = np.array([1000.0, 7000.0])
        T = [float(model.dyn_T[0])] * 2
        beta = [float(model.dyn_beta[0])] * 2
    else:
        T, beta = [float(v) for v in model.dyn_T], [float(v) for v in model.dyn_beta]
    out = {
        "actuator.pressure_shape": model.shape,
        f"actuator.{prefix}_u_min_pct": float(model.u_min),
        f"actuator.{prefix}_u_max_pct": float(model.u_max),
        "actuator.delay_s": float(model.delay_s),
        "actuator.hysteresis_pct": float(model.hysteresis_pct),
        "actuator.gain_ratio": float(model.gain_ratio),
        "actuator.position_p0_kPa": [float(v) for v in model.pos_p0 + model.dp0_kPa],
        "actuator.dynamics_N_rpm": [float(v) for v in dyn_N],
        "actuator.dynamics_T_s": T,
        "actuator.dynamics_beta": beta,
        "actuator.dynamics_close_ratio": float(model.close_ratio),
        "actuator.slow_share": float(model.slow_share),
        "actuator.slow_T_s": float(model.slow_T_s),
        "actuator.slow_direction": model.slow_direction,
    }
    if model.shape == "quadratic_plateau":
        out["actuator.plateau_pct"] = float(model.plateau_pct)
    return out
