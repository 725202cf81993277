"""Catalogue of candidate effects: each estimates its parameter, extends the model, and is judged on held-out data.

An effect function ``f(sub, params) -> Finding | None`` takes a submodel and the current model dict,
estimates the effect's parameter on the training split and returns the extended, refitted model.
:func:`judge` then decides from the held-out split whether the data support it.
"""

from dataclasses import dataclass, field

import numpy as np

MIN_GAIN = 0.05
"""Smallest relative reduction of the held-out mean squared error that counts as support."""
MIN_CONFIDENCE = 0.99
"""Smallest confidence that the held-out mean squared error went down (block bootstrap of the mean)."""
BLOCK_S = 0.5
"""Block length (s) over which squared-error differences are averaged before the bootstrap."""
BOOTSTRAP_RESAMPLES = 2000
"""Resamples of the block bootstrap."""


@dataclass
class Finding:
    """An effect's estimate: name, affected signal, parameters (reported), the extended model, evidence."""

    name: str
    signal: str
    parameters: dict
    after: dict
    evidence: dict = field(default_factory=dict)
    large_enough: bool = True
    gain: dict = field(default_factory=dict)
    confidence: float = 0.0
    supported: bool = False


def block_means(values, t_s, mask, block_s=BLOCK_S):
    """Means of ``values`` over consecutive blocks of block_s (s) restricted to ``mask`` (empty blocks dropped)."""
    block = np.floor((t_s[mask] - t_s[0]) / block_s).astype(np.int64)
    counts = np.bincount(block)
    sums = np.bincount(block, weights=values[mask])
    keep = counts > 0
    return sums[keep] / counts[keep]


def bootstrap_confidence(d, resamples=BOOTSTRAP_RESAMPLES):
    """Share of seeded bootstrap resamples of the block differences ``d`` with a positive mean; 0 if < 6 blocks."""
    if d.size < 6:
        return 0.0
    rng = np.random.default_rng(0)
    picks = rng.integers(0, d.size, size=(resamples, d.size))
    return float(np.mean(d[picks].mean(axis=1) > 0.0))


def judge(sub, before, finding):
    """Fill finding.gain (MSE before/after, train and held-out), confidence and supported from the held-out split."""
    r0 = sub.residual(before)
    r1 = sub.residual(finding.after)
    t = sub.data["t"]
    d = block_means(r0 * r0 - r1 * r1, t, sub.heldout)
    mse0 = float(np.mean(r0[sub.heldout] ** 2))
    mse1 = float(np.mean(r1[sub.heldout] ** 2))
    confidence = bootstrap_confidence(d)
    rel = 1.0 - mse1 / mse0 if mse0 > 0 else 0.0
    unit = {"p_wg": "kPa^2", "wg_pos": "%^2", "p_ic": "kPa^2", "u_fb": "%^2"}[sub.signal]
    finding.gain = {
        "metric": f"mean squared error of {sub.signal} ({unit})",
        "before": float(np.mean(r0[sub.train] ** 2)),
        "after": float(np.mean(r1[sub.train] ** 2)),
        "heldout": {"before": mse0, "after": mse1, "relative_gain": rel},
    }
    finding.confidence = confidence
    finding.supported = bool(finding.large_enough and rel >= MIN_GAIN and confidence >= MIN_CONFIDENCE)
    return finding


def refine_minimum(grid, sse):
    """Grid point of least sse refined by a parabola through its neighbours."""
    i = int(np.argmin(sse))
    if 0 < i < len(grid) - 1:
        y0, y1, y2 = sse[i - 1], sse[i], sse[i + 1]
        denom = y0 - 2.0 * y1 + y2
        if denom > 0:
            return float(grid[i] + 0.5 * (y0 - y2) / denom * (grid[1] - grid[0]))
    return float(grid[i])


def training_sse(sub, prediction):
    """Sum of squared residuals of ``prediction`` against the measured signal on the training split."""
    r = (sub.data[sub.signal] - prediction)[sub.train]
    return float(np.sum(r * r))
