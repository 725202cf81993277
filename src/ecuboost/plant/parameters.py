"""Plant parameters: shipped defaults, model-file overrides, validation, packing for numba (P_* indices, tables after).
"""

import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from ecuboost.errors import ModelParameterError, shown
from ecuboost.tomlfile import read_toml
from ecuboost.numeric.actuator import SHAPES
from ecuboost.numeric.restriction import critical_ratio, psi

SCALARS = (
    "gas.R_air", "gas.gamma_air", "gas.cp_air", "gas.R_exh", "gas.gamma_exh", "gas.cp_exh",
    "actuator.linear_u_min_pct", "actuator.linear_u_max_pct", "actuator.quadratic_u_min_pct",
    "actuator.quadratic_u_max_pct", "actuator.quadratic_alpha", "actuator.plateau_pct", "actuator.delay_s",
    "actuator.hysteresis_pct", "actuator.gain_ratio",
    "restriction.air_filter_area_m2", "restriction.intercooler_area_m2", "restriction.tol_kPa",
    "engine.displacement_m3", "engine.eta_vol", "engine.afr_stoich", "engine.lambda_", "engine.T_em_base_K",
    "engine.T_em_per_kg_s", "engine.T_em_max_K", "engine.intercooler_effectiveness",
    "engine.throttle_area_max_m2", "engine.throttle_area_leak_m2", "engine.exhaust_drop_kPa_s2_per_kg2",
    "engine.psi_linear_ratio",
    "volumes.intercooler_m3", "volumes.intake_manifold_m3", "volumes.exhaust_manifold_m3",
    "turbo.inertia_kg_m2", "turbo.friction_W_s2", "turbo.compressor_radius_m", "turbo.compressor_psi_max",
    "turbo.compressor_phi_max", "turbo.compressor_eta_max", "turbo.compressor_eta_phi_opt",
    "turbo.compressor_eta_width", "turbo.compressor_eta_min", "turbo.compressor_tip_speed_ref_m_s",
    "turbo.compressor_eta_speed_width", "turbo.turbine_area_m2", "turbo.turbine_radius_m",
    "turbo.turbine_eta_max", "turbo.turbine_bsr_opt", "turbo.turbine_eta_width", "turbo.turbine_power_scale",
    "turbo.wastegate_area_m2", "turbo.w_min_rad_s",
    "sensor.p_ic_bias_kPa", "sensor.p_ic_lag_s", "sensor.pulsation_kPa",
    "actuator.dynamics_close_ratio", "actuator.slow_share", "actuator.slow_T_s",
)
"""Scalars as 'section.key', in packed order."""

TABLES = {
    "actuator.position": ("position_N_rpm", "position_k_pct_per_kPa", "position_p0_kPa"),
    "actuator.dynamics": ("dynamics_N_rpm", "dynamics_T_s", "dynamics_beta"),
}
"""Speed tables: name -> (axis key, value keys) in [actuator]."""

SLOW_DIRECTIONS = {"both": 0, "closing": 1, "opening": 2}
"""Slow-mode directions: name -> code."""
CHOICES = {"actuator.pressure_shape": SHAPES, "actuator.slow_direction": SLOW_DIRECTIONS}
"""Parameters given by name, packed as their code."""

NONNEGATIVE = {"actuator.plateau_pct", "actuator.delay_s", "actuator.hysteresis_pct", "engine.throttle_area_leak_m2",
               "engine.exhaust_drop_kPa_s2_per_kg2", "turbo.friction_W_s2", "sensor.p_ic_lag_s",
               "sensor.pulsation_kPa", "turbo.wastegate_area_m2", "turbo.compressor_eta_speed_width",
               "actuator.gain_ratio", "actuator.slow_share"}
"""Scalars that may be zero; the rest, sensor bias aside, must be > 0."""

_INDEX = {name: i for i, name in enumerate(SCALARS)}
P_R_AIR = _INDEX["gas.R_air"]
P_GAMMA_AIR = _INDEX["gas.gamma_air"]
P_CP_AIR = _INDEX["gas.cp_air"]
P_R_EXH = _INDEX["gas.R_exh"]
P_GAMMA_EXH = _INDEX["gas.gamma_exh"]
P_CP_EXH = _INDEX["gas.cp_exh"]
P_LIN_UMIN = _INDEX["actuator.linear_u_min_pct"]
P_LIN_UMAX = _INDEX["actuator.linear_u_max_pct"]
P_QUAD_UMIN = _INDEX["actuator.quadratic_u_min_pct"]
P_QUAD_UMAX = _INDEX["actuator.quadratic_u_max_pct"]
P_ALPHA = _INDEX["actuator.quadratic_alpha"]
P_PLATEAU = _INDEX["actuator.plateau_pct"]
P_DELAY = _INDEX["actuator.delay_s"]
P_HYST = _INDEX["actuator.hysteresis_pct"]
P_GAIN_RATIO = _INDEX["actuator.gain_ratio"]
P_A_AF = _INDEX["restriction.air_filter_area_m2"]
P_A_IC = _INDEX["restriction.intercooler_area_m2"]
P_TOL = _INDEX["restriction.tol_kPa"]
P_VD = _INDEX["engine.displacement_m3"]
P_ETA_VOL = _INDEX["engine.eta_vol"]
P_AFR = _INDEX["engine.afr_stoich"]
P_LAMBDA = _INDEX["engine.lambda_"]
P_TEM0 = _INDEX["engine.T_em_base_K"]
P_TEM_K = _INDEX["engine.T_em_per_kg_s"]
P_TEM_MAX = _INDEX["engine.T_em_max_K"]
P_IC_EFF = _INDEX["engine.intercooler_effectiveness"]
P_A_TH_MAX = _INDEX["engine.throttle_area_max_m2"]
P_A_TH_LEAK = _INDEX["engine.throttle_area_leak_m2"]
P_EXH_DROP = _INDEX["engine.exhaust_drop_kPa_s2_per_kg2"]
P_PI_LIN = _INDEX["engine.psi_linear_ratio"]
P_V_IC = _INDEX["volumes.intercooler_m3"]
P_V_IM = _INDEX["volumes.intake_manifold_m3"]
P_V_EM = _INDEX["volumes.exhaust_manifold_m3"]
P_J = _INDEX["turbo.inertia_kg_m2"]
P_FRIC = _INDEX["turbo.friction_W_s2"]
P_RC = _INDEX["turbo.compressor_radius_m"]
P_PSI_MAX = _INDEX["turbo.compressor_psi_max"]
P_PHI_MAX = _INDEX["turbo.compressor_phi_max"]
P_ETAC_MAX = _INDEX["turbo.compressor_eta_max"]
P_ETAC_OPT = _INDEX["turbo.compressor_eta_phi_opt"]
P_ETAC_W = _INDEX["turbo.compressor_eta_width"]
P_ETAC_MIN = _INDEX["turbo.compressor_eta_min"]
P_U_REF = _INDEX["turbo.compressor_tip_speed_ref_m_s"]
P_ETAC_U = _INDEX["turbo.compressor_eta_speed_width"]
P_A_T = _INDEX["turbo.turbine_area_m2"]
P_RT = _INDEX["turbo.turbine_radius_m"]
P_ETAT_MAX = _INDEX["turbo.turbine_eta_max"]
P_BSR_OPT = _INDEX["turbo.turbine_bsr_opt"]
P_ETAT_W = _INDEX["turbo.turbine_eta_width"]
P_T_SCALE = _INDEX["turbo.turbine_power_scale"]
P_A_WG = _INDEX["turbo.wastegate_area_m2"]
P_W_MIN = _INDEX["turbo.w_min_rad_s"]
P_BIAS = _INDEX["sensor.p_ic_bias_kPa"]
P_LAG = _INDEX["sensor.p_ic_lag_s"]
P_PULSE = _INDEX["sensor.pulsation_kPa"]
P_CLOSE_RATIO = _INDEX["actuator.dynamics_close_ratio"]
P_SLOW_SHARE = _INDEX["actuator.slow_share"]
P_SLOW_T = _INDEX["actuator.slow_T_s"]
P_SHAPE = len(SCALARS)
P_POS_OFF = P_SHAPE + 1
P_POS_LEN = P_SHAPE + 2
P_DYN_OFF = P_SHAPE + 3
P_DYN_LEN = P_SHAPE + 4
P_PSI_LIN_AIR = P_SHAPE + 5    # derived: Psi at engine.psi_linear_ratio, air and exhaust gas
P_PSI_LIN_EXH = P_SHAPE + 6
P_PSI_CRIT_AIR = P_SHAPE + 7   # derived: Psi at the critical pressure ratio, air and exhaust gas
P_PSI_CRIT_EXH = P_SHAPE + 8
P_SLOW_DIR = P_SHAPE + 9       # code of actuator.slow_direction (SLOW_DIRECTIONS)
P_HEADER_LEN = P_SHAPE + 10
CHOICE_INDEX = {"actuator.pressure_shape": P_SHAPE, "actuator.slow_direction": P_SLOW_DIR}


@dataclass(frozen=True)
class PlantParameters:
    """Validated ``values``, ``sources`` (files read) and packed ``array``."""

    values: dict
    sources: tuple
    array: np.ndarray

    def __getitem__(self, name):
        """Parameter 'section.key' as given."""
        return self.values[name]

    def with_overrides(self, overrides: dict, source="overrides"):
        """Copy with validated 'section.key' -> value overrides."""
        values = dict(self.values)
        for name, value in overrides.items():
            if name not in values:
                raise ModelParameterError(f"{source}: unknown parameter {name!r}")
            values[name] = value
        return _build(values, self.sources + (source,))


def default_plant_path() -> Path:
    """The shipped plant file."""
    return Path(str(resources.files("ecuboost") / "data" / "plant.toml"))


def _flatten(doc, path):
    """TOML sections to 'section.key' -> value."""
    flat = {}
    for section, table in doc.items():
        if not isinstance(table, dict):
            raise ModelParameterError(f"{path}: key {section!r} must be inside a [section]")
        for key, value in table.items():
            flat[f"{section}.{key}"] = value
    return flat


def load_plant_parameters(path=None) -> PlantParameters:
    """Shipped parameters overridden by the model TOML at ``path``."""
    default = default_plant_path()
    values = _flatten(read_toml(default, ModelParameterError, "plant parameter file"), default)
    sources = (str(default),)
    if path is not None:
        overrides = _flatten(read_toml(path, ModelParameterError, "model file"), path)
        for name in overrides:
            if name not in values:
                raise ModelParameterError(f"{path}: unknown parameter {name!r} (known: see docs/plant.md)")
        values.update(overrides)
        sources += (str(path),)
    return _build(values, sources)


def _number(values, name, source):
    """Parameter ``name`` as a finite float, or ModelParameterError."""
    value = values[name]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ModelParameterError(f"{source}: {name} = {shown(value)} must be a finite number")
    return float(value)


def _table(values, name, source):
    """TABLES entry ``name`` as three validated float64 arrays."""
    keys = [f"actuator.{key}" for key in TABLES[name]]
    arrays = []
    for key in keys:
        value = values[key]
        if not isinstance(value, list) or not value:
            raise ModelParameterError(f"{source}: {key} must be a non-empty list of numbers")
        try:
            arrays.append(np.array([_number({key: v}, key, source) for v in value]))
        except ModelParameterError:
            raise ModelParameterError(f"{source}: {key} = {shown(value)} must hold finite numbers only") from None
    axis = arrays[0]
    for key, arr in zip(keys[1:], arrays[1:]):
        if arr.shape != axis.shape:
            raise ModelParameterError(f"{source}: {key} has {arr.size} values, {keys[0]} has {axis.size}")
    if np.any(np.diff(axis) <= 0):
        raise ModelParameterError(f"{source}: {keys[0]} must increase strictly")
    return arrays


def _build(values, sources) -> PlantParameters:
    """Validate and pack ``values``."""
    source = " + ".join(sources)
    header = np.empty(P_HEADER_LEN)
    for i, name in enumerate(SCALARS):
        header[i] = _number(values, name, source)
        signed = name == "sensor.p_ic_bias_kPa"
        if (name in NONNEGATIVE and header[i] < 0) or (name not in NONNEGATIVE and not signed and header[i] <= 0):
            bound = ">= 0" if name in NONNEGATIVE else "> 0"
            raise ModelParameterError(f"{source}: {name} = {shown(header[i])} must be {bound}")
    for name, codes in CHOICES.items():
        if values[name] not in codes:
            raise ModelParameterError(f"{source}: {name} = {shown(values[name])} must be one of {sorted(codes)}")
        header[CHOICE_INDEX[name]] = codes[values[name]]
    checks = (
        (P_LIN_UMIN, P_LIN_UMAX, "actuator.linear_u_min_pct < actuator.linear_u_max_pct"),
        (P_QUAD_UMIN, P_QUAD_UMAX, "actuator.quadratic_u_min_pct < actuator.quadratic_u_max_pct"),
    )
    for lo, hi, rule in checks:
        if not header[lo] < header[hi]:
            raise ModelParameterError(f"{source}: needs {rule}")
    if header[P_QUAD_UMIN] + header[P_PLATEAU] >= header[P_QUAD_UMAX]:
        raise ModelParameterError(f"{source}: actuator.plateau_pct leaves no active region")
    if not header[P_SLOW_SHARE] < 1.0:
        raise ModelParameterError(f"{source}: actuator.slow_share = {header[P_SLOW_SHARE]} must lie in [0, 1)")
    if not 0.0 < header[P_ALPHA] < 1.0:
        raise ModelParameterError(f"{source}: actuator.quadratic_alpha = {header[P_ALPHA]} must lie in (0, 1)")
    if not 0.0 < header[P_PI_LIN] < 1.0 or not 0.0 < header[P_IC_EFF] <= 1.0:
        raise ModelParameterError(f"{source}: engine.psi_linear_ratio and intercooler_effectiveness must lie in (0, 1)")
    pos = _table(values, "actuator.position", source)
    dyn = _table(values, "actuator.dynamics", source)
    if np.any(dyn[1] <= 0):
        raise ModelParameterError(f"{source}: actuator.dynamics_T_s must be > 0")
    if np.any(pos[1] < 0):
        raise ModelParameterError(f"{source}: actuator.position_k_pct_per_kPa must be >= 0")
    for gamma, lin, crit in ((header[P_GAMMA_AIR], P_PSI_LIN_AIR, P_PSI_CRIT_AIR),
                             (header[P_GAMMA_EXH], P_PSI_LIN_EXH, P_PSI_CRIT_EXH)):
        header[lin] = psi(header[P_PI_LIN], gamma)
        header[crit] = psi(critical_ratio(gamma), gamma)
    header[P_POS_OFF] = P_HEADER_LEN
    header[P_POS_LEN] = pos[0].size
    header[P_DYN_OFF] = P_HEADER_LEN + 3 * pos[0].size
    header[P_DYN_LEN] = dyn[0].size
    array = np.concatenate([header, *pos, *dyn])
    array.setflags(write=False)
    return PlantParameters(dict(values), tuple(sources), array)
