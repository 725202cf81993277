"""Catalogue of candidate effects: one class per effect, registered in :data:`EFFECTS` (CATALOGUE order).

analysis.selection judges and selects their estimates; the tests' oracles are in tests/oracles.
"""

from dataclasses import dataclass, field, replace
from functools import lru_cache
from importlib import import_module

import numpy as np

from ecuboost.analysis import series
from ecuboost.analysis.residuals import whiteness
from ecuboost.numeric.compiled import array_kernel

MIN_GAIN = 0.05
"""Smallest relative reduction of the held-out mean squared error that counts as support."""
MIN_CONFIDENCE = 0.99
"""Smallest confidence that the held-out mean squared error went down (block bootstrap of the mean)."""
BLOCK_S = 0.5
"""Block length (s) over which squared-error differences are averaged before the bootstrap."""
BOOTSTRAP_RESAMPLES = 2000
"""Resamples of the block bootstrap."""
GRID_STRIDE = 4
"""Spacing (grid points) of the coarse pass of a grid search."""
MODEL_STRUCTURE = "model_structure"
"""What a path whose structure cannot describe its output is reported as (the report's key, a withheld finding's
reason)."""


@dataclass(frozen=True)
class Finding:
    """An effect's estimate: reported parameters, extended model, evidence, judgement."""

    name: str
    signal: str
    parameters: dict
    after: object
    evidence: dict = field(default_factory=dict)
    large_enough: bool = True
    gain: dict = field(default_factory=dict)
    confidence: float = 0.0
    supported: bool = False

    def replace(self, **changes) -> "Finding":
        """Copy with the given fields changed."""
        return replace(self, **changes)

    @property
    def offset(self):
        """The sensor offset (signal units) named, or None."""
        return self.parameters.get("bias")

    @property
    def gain_ratio(self):
        """The gain ratio named, or None."""
        return self.parameters.get("gain_ratio")


class Effect:
    """One catalogue effect; subclasses set the class attributes and implement the methods."""

    name = ""
    signals = ()
    """Measured signals (submodel outputs) the effect is tried on."""
    on_fallback = False
    """Whether the effect is also tried on an empirical fallback (its map would absorb the others)."""
    needs_motion = True
    """Whether the effect shows only where the output moves beyond white noise (dynamics, gains, delays); a level
    effect (an offset) shows on a steady record too."""
    def knob(self, signal):
        """(plant-file key, reported parameter) carrying the effect on ``signal``, or None."""
        return None

    def applies(self, sub) -> bool:
        """Whether the effect is tried on ``sub`` (its path passes one of its signals)."""
        return any(signal in self.signals for signal in sub.through)

    def estimate(self, sub, model):
        """Finding estimated on the training split, or None."""
        raise NotImplementedError

    def change(self, model, parameters, cols):
        """``model`` changed by the reported ``parameters`` (over the columns ``cols``)."""
        raise NotImplementedError

    def reported(self, finding) -> dict:
        """``finding``'s parameters as the report states them."""
        return finding.parameters


EFFECTS = {}
"""Effect name -> the registered effect, in registration order."""


def register(cls):
    """Class decorator: register one instance of the effect under its name."""
    if cls.name in EFFECTS:
        raise ValueError(f"effect {cls.name!r} registered twice")
    EFFECTS[cls.name] = cls()
    return cls


def candidates(sub):
    """The effects tried on ``sub`` (on a fallback those it carries; without motion level effects)."""
    tried = [e for e in EFFECTS.values() if e.applies(sub) and (e.on_fallback or not sub.empirical)]
    return tried if moves(sub) else [e for e in tried if not e.needs_motion]


def moves(sub):
    """Whether the output (usable samples) is more than white noise."""
    y = sub.data[sub.signal][sub.usable]
    return y.size > 0 and not whiteness(y - y.mean(), sub.data.fs_hz)["white"]


def block_means(values, t_s, mask, block_s=BLOCK_S, weighted=False):
    """Means of ``values`` over blocks of block_s (s) within ``mask``; ``weighted`` by sample count."""
    block = np.floor((t_s[mask] - t_s[0]) / block_s).astype(np.int64)
    counts = np.bincount(block)
    sums = np.bincount(block, weights=values[mask])
    keep = counts > 0
    return sums[keep] / (counts[keep].mean() if weighted else counts[keep])


@lru_cache(maxsize=1)
def bootstrap_picks(n, resamples):
    """Seeded resample indices (resamples, n), shared by every judgement."""
    index = np.uint16 if n <= np.iinfo(np.uint16).max + 1 else np.int32
    picks = np.random.default_rng(0).integers(0, n, size=(resamples, n)).astype(index)
    picks.flags.writeable = False
    return picks


def bootstrap_confidence(d, resamples=BOOTSTRAP_RESAMPLES):
    """Share of bootstrap resamples of block differences ``d`` with a positive mean (0 under 6)."""
    if d.size < 6:
        return 0.0
    return positive_share(d, bootstrap_picks(d.size, resamples))


@array_kernel
def positive_share(d, picks):
    """Share of the rows of ``picks`` whose values of ``d`` sum above 0."""
    positive = 0
    for row in range(picks.shape[0]):
        total = 0.0
        for i in range(picks.shape[1]):
            total += d[picks[row, i]]
        positive += total > 0.0
    return positive / picks.shape[0]


def record_view(sub):
    """On a fold, the submodel on the fitting samples, where a structure is chosen; else None."""
    chosen_on = sub.scheme.fit & sub.usable
    return sub.view(sub.scheme.fit, sub.scheme.heldout) if np.any(chosen_on != sub.train) else None


def refine_minimum(grid, sse):
    """Grid point of least sse, refined by a parabola."""
    i = int(np.argmin(sse))
    if 0 < i < len(grid) - 1:
        y0, y1, y2 = sse[i - 1], sse[i], sse[i + 1]
        denom = y0 - 2.0 * y1 + y2
        if denom > 0:
            return float(grid[i] + 0.5 * (y0 - y2) / denom * (grid[1] - grid[0]))
    return float(grid[i])


def grid_sse(evaluate, grid, stride=GRID_STRIDE):
    """Training sse ``evaluate(value)`` over ``grid``, coarse then fine near the best; +inf unevaluated."""
    sse = np.full(len(grid), np.inf)
    coarse = sorted(set(range(0, len(grid), stride)) | {len(grid) - 1})
    for i in coarse:
        sse[i] = evaluate(grid[i])
    best = int(np.argmin(sse))
    for i in range(max(best - stride + 1, 0), min(best + stride, len(grid))):
        if not np.isfinite(sse[i]):
            sse[i] = evaluate(grid[i])
    return sse


def training_sse(sub, prediction):
    """Sum of squared residuals of ``prediction`` on the training split."""
    return series.masked_sse(sub.data[sub.signal], prediction, sub.train)


CATALOGUE = ("pressure", "position", "sensor", "pulsation", "feedforward")
"""The effect modules in the order their effects are tried (within a module, in the order of their classes)."""


def load_catalogue():
    """Import the CATALOGUE modules; return EFFECTS in CATALOGUE order."""
    rank = {f"{__name__}.{module}": i for i, module in enumerate(CATALOGUE)}
    for module in CATALOGUE:
        import_module(f"{__name__}.{module}")
    ordered = sorted(EFFECTS.items(), key=lambda item: rank[type(item[1]).__module__])
    EFFECTS.clear()
    EFFECTS.update(ordered)
    return EFFECTS
