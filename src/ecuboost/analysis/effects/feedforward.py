"""The feedforward_error effect: in closed-loop data the feedback share stays away from zero where the map is off.

Per node of the feedforward grid (N x p_ref) the duty correction (% duty to add to the map) is fitted, over
the on-target samples nearest to that node (its bin: half a cell either side), to the feedback share u_fb
less the share the record needs with an exact map (the model's closed loop on the record, analysis.closed_loop:
the integrator settling after the spool, the turbo speeding up, the map's interpolation between nodes where the
plant's need is curved), as a tuner averages the logged feedback per speed bin. A node is estimated from its own
bin only: a node the data do not reach is not extrapolated from its neighbour's data. A map error shows in the
feedback share only as the loop takes it (after the spool the integrator needs seconds): each sample weighs by
the share of a map error the model's loop shows there. A node is supported when its bin carries at least
MIN_NODE_S seconds of samples and its 95 % confidence interval (residual variance about the bin fits, inflated
by the samples per BLOCK_S block: the samples are correlated) is narrower than MAX_CI_PCT either side.
Unsupported nodes keep the map's duty.
"""

import numpy as np

from ecuboost.analysis import closed_loop
from ecuboost.analysis.effects import BLOCK_S, Effect, Finding, record_view, register

MIN_CORRECTION_PCT = 2.0
"""Smallest supported correction (% duty) that counts."""
MIN_NODE_S = 1.0
"""Least samples (s) in a supported node's bin."""
MAX_CI_PCT = 1.5
"""Widest half confidence interval (% duty) of a supported node."""
Z_95 = 1.96
NO_STEADY_SAMPLE = "no sample to learn from: spool, transient, duty at a limit or cap, or off the path's samples"
"""Note of a node the record reaches without a sample the check uses."""


def bin_fit(sub, rows, shift_pct=closed_loop.SHIFT_PCT):
    """Corrections (% duty), half 95 % intervals (% duty) and samples (s) per grid node from the samples ``rows``: the
    feedback share less the share the record needs with an exact map, fitted per node's bin as the correction times
    the share of a map error of shift_pct (%) the loop shows at each sample (least squares)."""
    k = sub.N_axis.size * sub.p_ref_axis.size
    node, y, g = sub.bins[rows], (sub.data["u_fb"] - sub.needed)[rows], sub.response(shift_pct)[rows]
    count = np.bincount(node, minlength=k)
    gg = np.bincount(node, weights=g * g, minlength=k)
    correction = np.bincount(node, weights=g * y, minlength=k) / np.maximum(gg, 1e-12)
    r = y - g * correction[node]
    sigma2 = float(np.dot(r, r)) / max(r.size - np.count_nonzero(count), 1)
    per_block = max(1.0, BLOCK_S * sub.data.fs_hz)
    ci = np.hypot(Z_95 * np.sqrt(sigma2 * per_block / np.maximum(gg, 1e-12)), sub.gain_interval(rows))
    return correction, ci, count * seconds_per_sample(sub.data)


def seconds_per_sample(data):
    """Seconds (s) of record one valid sample stands for: the grid step over the share of valid samples (a jittered
    log leaves grid points far from any logged sample invalid; the log covered them all the same)."""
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
    """Duty correction correction_pct (% duty) per node of the feedforward map that on-target data support."""

    name = "feedforward_error"
    needs_motion = False
    signals = ("u_fb",)

    def estimate(self, sub, model):
        """Corrections per node fitted on the training samples; only supported nodes enter the model. A fold of a
        cross-validation refits the nodes supported on the record's fitting samples (those its own samples reach)."""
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
        """Bins under the effect's verdict: a bin is supported only when the effect is; a bin whose own interval and
        samples sufficed then says why no correction is named."""
        if finding.supported:
            return finding.parameters
        why = (f"no correction named: none reaches {MIN_CORRECTION_PCT:g} % duty" if not finding.large_enough
               else "no correction named: the effect is not supported on held-out data")
        return dict(finding.parameters, bins=[dict(b, supported=False, note=why if b["supported"] else b["note"])
                                              for b in finding.parameters["bins"]])
