"""A plant stepped from Python (bus peer, tuning experiments)."""

import math
import numbers

import numpy as np

from ecuboost.numeric.compiled import kernel
from ecuboost.errors import ScenarioError, SimulationDiverged, shown
from ecuboost.plant.engine import new_outputs, new_state, outputs_finite, plant_step
from ecuboost.plant.layout import O_P_IC, OUTPUT_NAMES, S_TIME
from ecuboost.plant.parameters import load_plant_parameters


@kernel
def advance_steps(params, state, out, n_steps, wg_dc_pct, throttle_pct, N_rpm, p_amb_kPa, T_amb_K):
    """n_steps at constant inputs (%, %, rpm, kPa, K); first non-finite step, else -1."""
    for i in range(n_steps):
        plant_step(params, state, out, wg_dc_pct, throttle_pct, N_rpm, p_amb_kPa, T_amb_K)
        if not outputs_finite(out):
            return i
    return -1


def diverged(out, t_s, where) -> SimulationDiverged:
    """SimulationDiverged naming the first non-finite output at t_s (s)."""
    j = int(np.flatnonzero(~np.isfinite(out))[0])
    return SimulationDiverged(f"{where}: the plant state is not finite at t = {t_s:.6g} s ({OUTPUT_NAMES[j]} = "
                              f"{out[j]}); the model cannot be simulated as given")


def _check_inputs(wg_dc_pct, throttle_pct, N_rpm):
    """ScenarioError unless duty, throttle in [0, 100] %, N in [1, 10000] rpm."""
    for name, value, lo, hi in (("wg_dc", wg_dc_pct, 0.0, 100.0), ("throttle", throttle_pct, 0.0, 100.0),
                                ("N", N_rpm, 1.0, 10000.0)):
        if not (isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value)
                and lo <= value <= hi):
            raise ScenarioError(f"plant input {name} = {shown(value)} must be a number in [{lo:g}, {hi:g}]")


class Plant:
    """One plant: ``params``, ambient (kPa, K), step ``dt_s`` (s)."""

    def __init__(self, params=None, p_amb_kPa=101.3, T_amb_K=298.0, dt_s=0.001):
        """Plant at rest; ``advance`` settles it."""
        self.params = params if params is not None else load_plant_parameters()
        self.p_amb_kPa = float(p_amb_kPa)
        self.T_amb_K = float(T_amb_K)
        self.dt_s = float(dt_s)
        self.state = new_state(self.params, self.dt_s, self.p_amb_kPa, self.T_amb_K)
        self.out = new_outputs()

    @property
    def t(self) -> float:
        """Plant time (s)."""
        return float(self.state[S_TIME])

    def step(self, wg_dc_pct, throttle_pct, N_rpm) -> float:
        """One step at duty, throttle (%), N (rpm); measured p_ic (kPa)."""
        return self.advance(self.dt_s, wg_dc_pct, throttle_pct, N_rpm)

    def advance(self, duration_s, wg_dc_pct, throttle_pct, N_rpm) -> float:
        """Advance max(1, round(duration_s/dt_s)) steps; measured p_ic (kPa)."""
        _check_inputs(wg_dc_pct, throttle_pct, N_rpm)
        if not (isinstance(duration_s, numbers.Real) and math.isfinite(duration_s) and duration_s >= 0.0):
            raise ScenarioError(f"plant advance: duration_s = {shown(duration_s)} must be a finite number >= 0")
        n = max(int(round(duration_s / self.dt_s)), 1)
        bad = advance_steps(self.params.array, self.state, self.out, n, float(wg_dc_pct), float(throttle_pct),
                            float(N_rpm), self.p_amb_kPa, self.T_amb_K)
        if bad >= 0:
            raise diverged(self.out, self.state[S_TIME], f"plant ({self.params.sources[-1]})")
        return float(self.out[O_P_IC])

    def outputs(self) -> dict:
        """Last signals by name (kPa, %, kg/s, rad/s, K)."""
        return {name: float(value) for name, value in zip(OUTPUT_NAMES, self.out)}
