"""The feedforward_error effect: the duty correction (% duty) per map node the feedback share supports.

Each node from its own bin (half a cell either side), never extrapolated from a neighbour's; supported with
MIN_NODE_S of samples and a 95 % interval within MAX_CI_PCT. Unsupported nodes keep the map's duty.
"""

import numpy as np

from ecuboost.analysis import closed_loop
from ecuboost.analysis.effects import BLOCK_S, Effect, Finding, record_view, register
from ecuboost.analysis.feedforward import Z_95, FeedforwardModel

MIN_CORRECTION_PCT = 2.0
"""Smallest supported correction (% duty) that counts."""
MIN_NODE_S = FeedforwardModel.OWN_NODE_S
"""Least samples (s) in a supported node's bin."""
MAX_CI_PCT = 1.5
"""Widest half 95 % interval (% duty) of a supported node."""
VARIANCE_ROUNDS = 6
"""Rounds of the residual variance's fixed point in bin_fit."""
NO_STEADY_SAMPLE = "no sample to learn from: spool, transient, duty at a limit or cap, or off the path's samples"
"""Note of a node the record reaches without a usable sample."""


def bin_fit(sub, rows, shift_pct=closed_loop.SHIFT_PCT):
    """Corrections (% duty), half 95 % intervals (% duty) and samples (s) per node from the samples ``rows``.

    Weighted least squares on the shown share per bin; weight 1 / (sigma^2 + gain_sd^2), sigma^2 where the
    weighted chi-square equals its degrees of freedom. The gain's share is common to a bin: it adds in full.
    """
    k = sub.N_axis.size * sub.p_ref_axis.size
    node, y, g = sub.bins[rows], (sub.data["u_fb"] - sub.needed)[rows], sub.response(shift_pct)[rows]
    count = np.bincount(node, minlength=k)
    share2 = sub.gain_sd(rows) ** 2
    dof = max(y.size - np.count_nonzero(count), 1)
    r = y - g * per_node(node, y, g, np.ones(y.size), k)[node]
    sigma2 = max(float(np.dot(r, r)) / dof, 1e-12)
    for _ in range(VARIANCE_ROUNDS):
        w = 1.0 / (sigma2 + share2)
        r = y - g * per_node(node, y, g, w, k)[node]
        sigma2 = max(sigma2 * float(np.sum(w * r * r)) / dof, 1e-12)
    w = 1.0 / (sigma2 + share2)
    correction = per_node(node, y, g, w, k)
    wgg = np.maximum(np.bincount(node, weights=w * g * g, minlength=k), 1e-12)
    per_block = max(1.0, BLOCK_S * sub.data.fs_hz)
    statistical = sigma2 * per_block * np.bincount(node, weights=(w * g) ** 2, minlength=k) / wgg ** 2
    gain = np.bincount(node, weights=w * g * np.sqrt(share2), minlength=k) / wgg
    return correction, Z_95 * np.sqrt(statistical + gain ** 2), count * seconds_per_sample(sub.data)


def per_node(node, y, g, w, k):
    """Weighted least squares of y on g per node (% duty): sum(w g y) / sum(w g g)."""
    wgg = np.bincount(node, weights=w * g * g, minlength=k)
    return np.bincount(node, weights=w * g * y, minlength=k) / np.maximum(wgg, 1e-12)


def seconds_per_sample(data):
    """Seconds (s) one valid sample stands for: the grid step over the share of valid samples (jittered logs)."""
    return 1.0 / (data.fs_hz * max(float(np.mean(data.valid)), 1e-9))


def spool_phases(sub):
    """Stretches with the duty at its cap and boost below target: [{'t_start_s', 't_end_s', 'N_rpm'}]."""
    mask = sub.spooling()
    d = sub.data
    edges = np.flatnonzero(np.diff(np.r_[0, mask.astype(int), 0]))
    return [{"t_start_s": float(d["t"][a]), "t_end_s": float(d["t"][b - 1]),
             "N_rpm": [float(d["N"][a]), float(d["N"][b - 1])]} for a, b in zip(edges[::2], edges[1::2])]


@register
class FeedforwardError(Effect):
    """Duty correction correction_pct (% duty) per node of the feedforward map that the data support."""

    name = "feedforward_error"
    needs_motion = False
    signals = ("u_fb",)

    def estimate(self, sub, model):
        """Corrections of the supported nodes on the training samples; a fold refits the whole record's choice."""
        if sub.train.sum() < 10:
            return None
        whole = record_view(sub)
        if whole is not None:
            found = self.estimate(whole, model)
            if found is None:
                return None
            chosen = np.ravel(found.after.ff_correction) != 0.0
            c, _, weight = bin_fit(sub, sub.train, closed_loop.shift_for(found.after.ff_correction))
            correction = np.where(chosen & (weight > 0), c, 0.0).reshape(sub.N_axis.size, sub.p_ref_axis.size)
            return found.replace(after=model.replace(ff_correction=correction))
        c, ci, weight = bin_fit(sub, sub.train)
        supported = (weight >= MIN_NODE_S) & (ci <= MAX_CI_PCT)
        shift = closed_loop.shift_for(c[supported])
        c, ci, weight = bin_fit(sub, sub.train, shift)  # the loop's response to an error of their size
        supported = (weight >= MIN_NODE_S) & (ci <= MAX_CI_PCT)
        correction = np.where(supported, c, 0.0).reshape(sub.N_axis.size, sub.p_ref_axis.size)
        after = model.replace(ff_correction=correction)
        bins = []
        reached = np.zeros(weight.size, bool)
        reached[sub.bins[sub.data.valid]] = True
        for node in np.flatnonzero((weight > 0) | reached):
            i, j = divmod(int(node), sub.p_ref_axis.size)
            note = "supported" if supported[node] else NO_STEADY_SAMPLE if weight[node] == 0 else (
                "not enough samples" if weight[node] < MIN_NODE_S else "confidence interval too wide")
            bins.append({"N_rpm": float(sub.N_axis[i]), "p_ref_kPa": float(sub.p_ref_axis[j]),
                         "correction_pct": float(c[node]), "ci95_pct": float(ci[node]),
                         "samples_s": float(weight[node]), "supported": bool(supported[node]), "note": note})
        spool = spool_phases(sub)
        evidence = dict(sub.describe_path(), samples=int(sub.train.sum()), duty_cap_pct=sub.cap,
                        spool_phases_at_cap=spool, spool_s=float(np.sum(sub.spooling())) / sub.data.fs_hz,
                        response_shift_pct=shift)
        large = bool(supported.any()) and float(np.max(np.abs(c[supported]))) >= MIN_CORRECTION_PCT
        return Finding(self.name, sub.signal, {"bins": bins}, after, evidence, large)

    def reported(self, finding):
        """Bins under the effect's verdict: supported only when the effect is, else with why none is named."""
        if finding.supported:
            return finding.parameters
        why = (f"no correction named: none reaches {MIN_CORRECTION_PCT:g} % duty" if not finding.large_enough
               else "no correction named: the effect is not supported on held-out data")
        return dict(finding.parameters, bins=[dict(b, supported=False, note=why if b["supported"] else b["note"])
                                              for b in finding.parameters["bins"]])
