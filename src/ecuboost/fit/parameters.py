"""What makes one engine's boost system differ from another's, as fit coordinates.

A coordinate z is a scale (z = ln(value / nominal)) or an offset (z = value - nominal, key's unit); ``prior_std``
is how far engines plausibly differ from the shipped one, the fit's regularisation.
"""

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Candidate:
    """One fit coordinate: plant-file keys, 'scale' or 'offset', prior std and bounds in z, unit."""

    name: str
    keys: tuple
    kind: str
    prior_std: float
    lower: float
    upper: float
    unit: str
    meaning: str
    floor: float = None
    """Smallest physical value of an offset candidate (its z bounds move with the start model's value)."""

    def value(self, nominal, z):
        """The physical value (first key's unit) at coordinate z."""
        return nominal * math.exp(z) if self.kind == "scale" else nominal + z


def _scale(name, keys, spread, meaning, widest=3.0):
    """A scale candidate: engines differ by a factor of about 1 +- spread; bounds at ``widest`` prior stds."""
    std = math.log(1.0 + spread)
    return Candidate(name, keys, "scale", std, -widest * std, widest * std, "ratio", meaning)


CANDIDATES = (
    _scale("turbine_power", ("turbo.turbine_power_scale",), 0.3, "turbine power scale"),
    _scale("compressor_efficiency", ("turbo.compressor_eta_max", "turbo.compressor_eta_min"), 0.1,
           "compressor efficiency scale", widest=2.5),
    _scale("compressor_flow", ("turbo.compressor_phi_max",), 0.2, "compressor flow scale"),
    _scale("wastegate_gain", ("actuator.gain_ratio",), 0.3, "wastegate actuator gain (k of eq. 2.1)"),
    Candidate("spring_pressure", ("actuator.position_p0_kPa",), "offset", 15.0, -45.0, 45.0, "kPa",
              "wastegate spring pressure p0 of eq. 2.1"),
    _scale("inertia", ("turbo.inertia_kg_m2",), 1.0, "turbo inertia"),
    _scale("friction", ("turbo.friction_W_s2",), 1.0, "turbo bearing friction"),
    _scale("volumetric_efficiency", ("engine.eta_vol",), 0.1, "volumetric efficiency"),
    _scale("intake_volume", ("volumes.intercooler_m3", "volumes.intake_manifold_m3"), 0.5,
           "intercooler and intake manifold volumes"),
    _scale("actuator_time", ("actuator.dynamics_T_s",), 0.5, "wastegate position time constants (eq. 2.6)"),
    Candidate("p_ic_lag", ("sensor.p_ic_lag_s",), "offset", 0.1, 0.0, 0.5, "s", "boost sensor lag", floor=0.0),
)
"""Every candidate, in fit-coordinate order."""
NAMES = tuple(c.name for c in CANDIDATES)


def by_name(name) -> Candidate:
    """The candidate called ``name``."""
    return CANDIDATES[NAMES.index(name)]


def prior_std() -> np.ndarray:
    """Prior standard deviation of every coordinate (z units)."""
    return np.array([c.prior_std for c in CANDIDATES])


def bounds(base) -> tuple:
    """(lower, upper) coordinate bounds (z units) around ``base``."""
    lower = np.array([c.lower for c in CANDIDATES])
    upper = np.array([c.upper for c in CANDIDATES])
    for i, c in enumerate(CANDIDATES):
        if c.floor is not None:
            shift = c.floor - nominal_value(base, c)
            lower[i], upper[i] = c.lower + shift, c.upper + shift
    return lower, upper


def overrides(base, z) -> dict:
    """Plant-file overrides ('section.key' -> value) of coordinates ``z`` on ``base``."""
    out = {}
    for candidate, zi in zip(CANDIDATES, z):
        if zi == 0.0:
            continue
        for key in candidate.keys:
            nominal = base[key]
            if isinstance(nominal, list):
                out[key] = [candidate.value(float(v), float(zi)) for v in nominal]
            else:
                out[key] = candidate.value(float(nominal), float(zi))
    return out


def nominal_value(base, candidate) -> float:
    """The candidate's value in ``base``: the first key's scalar or its table's mean."""
    value = base[candidate.keys[0]]
    return float(np.mean(value)) if isinstance(value, list) else float(value)
