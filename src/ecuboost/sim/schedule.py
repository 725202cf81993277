"""Input schedules: speed (rpm), throttle, duty (%) and boost reference (kPa) at knot times (s), each interval
held at its first knot's values or, with ``ramp[k]``, ramped linearly to knot k.
"""

from dataclasses import dataclass

import numpy as np

from ecuboost.numeric.compiled import kernel
from ecuboost.errors import ScenarioError, shown

IN_N = 0          # engine speed [rpm]
IN_THROTTLE = 1   # throttle [%]
IN_WG_DC = 2      # wastegate duty [%]
IN_P_REF = 3      # boost reference [kPa]
IN_LEN = 4
INPUT_NAMES = ("N", "throttle", "wg_dc", "p_ref")
"""Schema name of each input column."""
RANGES = {"N": (1.0, 10000.0), "throttle": (0.0, 100.0), "wg_dc": (0.0, 100.0), "p_ref": (1.0, 1000.0)}
"""Allowed value range of every input (rpm, %, %, kPa)."""


@dataclass(frozen=True)
class Schedule:
    """Knot times (s), values per knot (columns IN_*) and ramp flags, float64 arrays."""

    t: np.ndarray
    values: np.ndarray
    ramp: np.ndarray

    @classmethod
    def constant(cls, N_rpm, throttle_pct=100.0, wg_dc_pct=np.nan, p_ref_kPa=np.nan):
        """Return a schedule holding one set of inputs (rpm, %, %, kPa) for ever."""
        return cls(np.zeros(1), np.array([[N_rpm, throttle_pct, wg_dc_pct, p_ref_kPa]], dtype=np.float64),
                   np.zeros(1))

    def check(self, needed, source="schedule"):
        """Raise ScenarioError unless knots start at 0 s and increase and the ``needed`` inputs are in RANGES."""
        t, values, ramp = (np.asarray(a, dtype=np.float64) for a in (self.t, self.values, self.ramp))
        if t.ndim != 1 or t.size == 0 or values.shape != (t.size, IN_LEN) or ramp.shape != t.shape:
            raise ScenarioError(f"{source}: needs t (n,), values (n, {IN_LEN}) and ramp (n,) arrays")
        if t[0] != 0.0 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0.0):
            raise ScenarioError(f"{source}: knot times must start at 0 s and increase, got {t.tolist()}")
        for name in needed:
            column = values[:, INPUT_NAMES.index(name)]
            lo, hi = RANGES[name]
            bad = np.flatnonzero(~((column >= lo) & (column <= hi)))
            if bad.size:
                raise ScenarioError(f"{source}: knot {bad[0] + 1} (t = {t[bad[0]]:g} s): {name} = {shown(column[bad[0]])} "
                                    f"must lie in [{lo:g}, {hi:g}]")

    def first(self):
        """Return the schedule holding this one's t = 0 values."""
        return Schedule(self.t[:1].copy(), self.values[:1].copy(), np.zeros(1))


@kernel
def advance_knot(t_knots, k, t_s):
    """Return the last knot at or before t_s (s), searching forward from knot k."""
    while k + 1 < t_knots.shape[0] and t_knots[k + 1] <= t_s:
        k += 1
    return k


@kernel
def input_at(t_knots, values, ramp, k, t_s, col):
    """Return input ``col`` at t_s (s) in knot k's interval: held, or ramped towards knot k+1."""
    if k + 1 < t_knots.shape[0] and ramp[k + 1] > 0.0:
        w = (t_s - t_knots[k]) / (t_knots[k + 1] - t_knots[k])
        return values[k, col] + w * (values[k + 1, col] - values[k, col])
    return values[k, col]
