"""The compiled plant driven by a record's logged inputs: simulated outputs and their sensitivities.

A segment warms up on its first inputs; its first BURN_IN_S judge nothing (the engine was not at rest there).
"""

import math
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from ecuboost.errors import SimulationDiverged
from ecuboost.fit import parameters
from ecuboost.sim.schedule import RANGES, Schedule
from ecuboost.sim import Conditions
from ecuboost.sim.simulate import simulate_open_loop

OUTPUTS = ("p_ic", "p_im", "m_air", "w_tc", "wg_pos", "p_wg")
"""Plant outputs the fit compares with the record wherever it logs them."""
NOISE_FLOOR = {"p_ic": 0.1, "p_im": 0.1, "m_air": 0.0005, "w_tc": 50.0, "wg_pos": 0.2, "p_wg": 0.1}
"""Smallest noise (signal units: kPa, kg/s, rad/s, %) an output is weighted with: a log's resolution."""
BURN_IN_S = 3.0
BURN_IN_SHARE = 0.2
"""Burn-in BURN_IN_S (s) of a segment left out of every residual, at most this share of it."""
DEFAULTS = {"throttle": 100.0, "p_amb": 101.3, "T_amb": 298.0}
"""Inputs (%, kPa, K) taken as constant when a record does not log them; the fit says so."""
FIT_BUDGET_S = 120.0
"""Simulated time (s) per evaluation: longer records are fitted on windows of WINDOW_S spread over them."""
WINDOW_S = 30.0
WARMUP_S = 4.0
"""Warm-up (s) of every segment on its first inputs (the turbo settles within it)."""
FD_SHARE = 0.1
"""Finite-difference step as a share of a coordinate's (posterior) std: a step of the prior's spread stalls near the optimum."""
FD_FLOOR = 0.002
"""Smallest finite-difference step, as a share of the prior standard deviation."""
DIVERGED = 1e4
"""Whitened residual of every sample where the plant diverges at the coordinates tried."""
THREADS = 2
"""Simulations of a Jacobian run side by side (the compiled loop releases the GIL)."""


@dataclass(frozen=True)
class Segment:
    """Samples start..stop simulated as one run."""

    start: int
    stop: int


def record_segments(data):
    """One segment per record."""
    return tuple(Segment(p.start, p.stop) for p in data.records())


def fit_segments(data, mask):
    """The records, or windows of WINDOW_S over ``mask`` beyond FIT_BUDGET_S."""
    if np.sum(mask) / data.fs_hz <= FIT_BUDGET_S:
        return record_segments(data)
    width = int(WINDOW_S * data.fs_hz)
    tiles = [Segment(a, min(a + width, p.stop)) for p in data.records() for a in range(p.start, p.stop, width)
             if np.any(mask[a:a + width])]
    n = int(FIT_BUDGET_S // WINDOW_S)
    return tuple(tiles[int(i)] for i in np.unique(np.linspace(0, len(tiles) - 1, n).round()))


def missing_inputs(data):
    """Inputs of DEFAULTS the record does not log."""
    return [name for name in DEFAULTS if name not in data]


class Drive:
    """The plant on ``base`` driven by ``data`` over ``segments``."""

    def __init__(self, data, base, segments, outputs, tick=None):
        """Prepare the segments' schedules (s, rpm, %, kPa, K); ``tick`` is called per simulation."""
        self.tick = tick or (lambda: None)
        self.fd_step = FD_SHARE * parameters.prior_std()
        self.data, self.base, self.segments, self.outputs = data, base, segments, tuple(outputs)
        self.runs = []
        for seg in segments:
            rows = slice(seg.start, seg.stop)
            t = data["t"][rows] - data["t"][seg.start]
            inputs = {n: (data[n][rows] if n in data else np.full(t.size, DEFAULTS[n])) for n in DEFAULTS}
            N = np.clip(data["N"][rows], *RANGES["N"])
            duty = np.clip(data["wg_dc"][rows], *RANGES["wg_dc"])
            throttle = np.clip(inputs["throttle"], *RANGES["throttle"])
            values = np.column_stack([N, throttle, duty, np.full(t.size, np.nan)])
            self.runs.append((rows, t, Schedule(t, values, np.ones(t.size)), float(np.median(inputs["p_amb"])),
                              float(np.median(inputs["T_amb"]))))

    def set_fd_steps(self, posterior_share):
        """Steps FD_SHARE of each posterior std, at least FD_FLOOR of the prior's."""
        self.fd_step = parameters.prior_std() * np.maximum(FD_SHARE * np.asarray(posterior_share), FD_FLOOR)

    def judged(self):
        """Valid samples in a segment after its burn-in."""
        mask = np.zeros(len(self.data), dtype=bool)
        for seg in self.segments:
            burn = int(math.ceil(min(BURN_IN_S * self.data.fs_hz, BURN_IN_SHARE * (seg.stop - seg.start))))
            mask[seg.start + burn:seg.stop] = True
        return mask & self.data.valid

    def simulate(self, z):
        """{output: simulated values, NaN outside the segments} at ``z``."""
        plant = self.base.with_overrides(parameters.overrides(self.base, z), "fit")
        out = {name: np.full(len(self.data), np.nan) for name in self.outputs}
        for rows, t, schedule, p_amb, T_amb in self.runs:
            cols = simulate_open_loop(plant, schedule, float(t[-1]), sample_rate_Hz=self.data.fs_hz,
                                      conditions=Conditions(p_amb, T_amb, warmup_s=WARMUP_S),
                                      outputs=("t",) + self.outputs)
            for name in self.outputs:
                out[name][rows] = np.interp(t, cols["t"], cols[name])
        self.tick()
        return out

    def residual(self, z, mask, sigma):
        """(simulated - logged) / sigma on ``mask``; DIVERGED where the plant diverges."""
        try:
            sim = self.simulate(z)
        except SimulationDiverged:
            return np.full(int(np.sum(mask)) * len(self.outputs), DIVERGED)
        return np.concatenate([(sim[n][mask] - self.data[n][mask]) / sigma[n] for n in self.outputs])

    def jacobian(self, z, mask, sigma, columns, at=None):
        """(residual at z, forward differences on ``columns``); ``at``: residual at z if known."""
        r0 = self.residual(z, mask, sigma) if at is None else at
        step = self.fd_step
        lower, upper = parameters.bounds(self.base)
        moves = []
        for i in columns:
            h = step[i] if z[i] + step[i] <= upper[i] else -step[i]
            moved = np.array(z, dtype=float)
            moved[i] += h
            moves.append((moved, h))
        with ThreadPoolExecutor(THREADS) as pool:
            residuals = list(pool.map(lambda move: self.residual(move[0], mask, sigma), moves))
        J = np.empty((r0.size, len(columns)))
        for j, (r, (_, h)) in enumerate(zip(residuals, moves)):
            J[:, j] = (r - r0) / h
        return r0, J


def noise_levels(data, outputs):
    """White noise per output (signal units), at least NOISE_FLOOR."""
    return {name: max(float(data.noise(name)), NOISE_FLOOR[name]) for name in outputs}


def logged_outputs(data):
    """The OUTPUTS ``data`` logs."""
    return tuple(name for name in OUTPUTS if name in data)
