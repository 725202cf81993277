"""The feedforward_error effect: in closed-loop data the feedback share stays away from zero where the map is off.

Per node of the feedforward grid (N x p_ref) the duty correction (% duty to add to the map) is the
least-squares fit of the on-target feedback share u_fb by the map's own bilinear interpolation and the
boost error (see FeedforwardModel), with a light coupling of neighbouring nodes that both have data, so
that data between two columns move both and a node at the edge of the data does not trade off against
its neighbour. A node is
supported when it carries at least MIN_NODE_S seconds of samples and its 95 % confidence interval
(sample covariance, inflated by the samples per BLOCK_S block: the samples are correlated) is
narrower than MAX_CI_PCT either side. Unsupported nodes keep the map's duty (no extrapolation).
"""

import numpy as np

from ecuboost.analysis.effects import BLOCK_S, Effect, Finding, register

MIN_CORRECTION_PCT = 2.0
"""Smallest supported correction (% duty) that counts."""
MIN_NODE_S = 1.0
"""Least sample weight (s of samples) of a supported node."""
MAX_CI_PCT = 1.5
"""Widest half confidence interval (% duty) of a supported node."""
COUPLING = 1e-2
"""Weight of the equal-neighbours term (along N and p_ref), relative to the largest node weight."""
Z_95 = 1.96


def neighbour_differences(n_N, n_p, width, weight):
    """Rows e_a - e_b (``width`` columns) for every pair of neighbouring nodes of an n_N x n_p grid both with data."""
    pairs = [(i * n_p + j, i * n_p + j + 1) for i in range(n_N) for j in range(n_p - 1)]
    pairs += [(i * n_p + j, (i + 1) * n_p + j) for i in range(n_N - 1) for j in range(n_p)]
    pairs = [(a, b) for a, b in pairs if weight[a] > 0 and weight[b] > 0]
    D = np.zeros((len(pairs), width))
    for row, (a, b) in enumerate(pairs):
        D[row, a], D[row, b] = 1.0, -1.0
    return D


def node_fit(sub, rows):
    """Corrections (% duty), half 95 % intervals (% duty), sample weights (s) per grid node and fb_per_kPa.

    Least squares of u_fb on the bilinear node weights and the boost error, from the samples ``rows``.
    """
    n_N, n_p = sub.N_axis.size, sub.p_ref_axis.size
    k = n_N * n_p
    idx, w, y, e = sub.nodes[rows], sub.weights[rows], sub.data["u_fb"][rows], sub.boost_error()[rows]
    pairs = (idx[:, :, None] * k + idx[:, None, :]).ravel()
    A = np.zeros((k + 1, k + 1))
    A[:k, :k] = np.bincount(pairs, weights=(w[:, :, None] * w[:, None, :]).ravel(), minlength=k * k).reshape(k, k)
    A[:k, k] = A[k, :k] = np.bincount(idx.ravel(), weights=(w * e[:, None]).ravel(), minlength=k)
    A[k, k] = float(np.dot(e, e))
    b = np.append(np.bincount(idx.ravel(), weights=(w * y[:, None]).ravel(), minlength=k), float(np.dot(e, y)))
    weight = np.bincount(idx.ravel(), weights=w.ravel(), minlength=k)
    scale = max(float(np.max(np.diag(A))), 1.0)
    D = neighbour_differences(n_N, n_p, k + 1, weight)
    H = A + COUPLING * scale * (D.T @ D) + 1e-9 * scale * np.eye(k + 1)
    H_inv = np.linalg.inv(H)
    x = H_inv @ b
    r = y - np.sum(x[idx] * w, axis=1) - x[k] * e
    per_block = max(1.0, BLOCK_S * sub.data.fs_hz)
    sigma2 = float(np.sum(r * r)) / max(r.size - 1, 1)
    cov = sigma2 * per_block * (H_inv @ A @ H_inv)
    ci = Z_95 * np.sqrt(np.maximum(np.diag(cov), 0.0))
    return x[:k], ci[:k], weight / sub.data.fs_hz, float(x[k])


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
    DRAW_SPEEDS_RPM = (2500.0, 3500.0, 4500.0)
    """Rows of the default feedforward map (rpm) the tests hide an error at."""

    def estimate(self, sub, model):
        """Corrections per node fitted on the training samples; only supported nodes enter the model."""
        if sub.train.sum() < 10:
            return None
        c, ci, weight, fb_per_kPa = node_fit(sub, sub.train)
        supported = (weight >= MIN_NODE_S) & (ci <= MAX_CI_PCT)
        correction = np.where(supported, c, 0.0).reshape(sub.N_axis.size, sub.p_ref_axis.size)
        after = sub.fit_free(model.replace(ff_correction=correction, fb_per_kPa=fb_per_kPa))
        bins = []
        for node in np.flatnonzero(weight > 0):
            i, j = divmod(int(node), sub.p_ref_axis.size)
            note = "supported" if supported[node] else (
                "not enough samples" if weight[node] < MIN_NODE_S else "confidence interval too wide")
            bins.append({"N_rpm": float(sub.N_axis[i]), "p_ref_kPa": float(sub.p_ref_axis[j]),
                         "correction_pct": float(c[node]), "ci95_pct": float(ci[node]),
                         "samples_s": float(weight[node]), "supported": bool(supported[node]), "note": note})
        spool = spool_phases(sub)
        evidence = {"on_target_samples": int(sub.train.sum()), "duty_cap_pct": sub.cap,
                    "feedback_per_kPa_of_boost_error": after.fb_per_kPa,
                    "spool_phases_at_cap": spool, "spool_s": float(np.sum(sub.spooling())) / sub.data.fs_hz}
        large = bool(supported.any()) and float(np.max(np.abs(c[supported]))) >= MIN_CORRECTION_PCT
        return Finding(self.name, sub.signal, {"bins": bins}, after, evidence, large)

    def draw(self, rng, nominal, speeds=DRAW_SPEEDS_RPM, magnitude_pct=(3.0, 8.0), smooth=False):
        """A duty correction of magnitude_pct (%) at each of ``speeds`` (rpm), the same at every p_ref.

        Each speed draws its own sign, or (``smooth``) one sign and level for all, varied by up to 0.5 %.
        """
        if not smooth:
            return {"correction_pct": {float(N): -float(rng.choice((-1.0, 1.0)) * rng.uniform(*magnitude_pct))
                                       for N in speeds}}
        sign, level = float(rng.choice((-1.0, 1.0))), float(rng.uniform(*magnitude_pct))
        return {"correction_pct": {float(N): sign * (level + float(rng.uniform(-0.5, 0.5))) for N in speeds}}

    def matches(self, truth, parameters, fs_hz):
        """The speeds the data cover (truth 'covered_rpm', default all hidden) have supported bins; each within 1 %."""
        hidden = truth["correction_pct"]
        supported = [b for b in parameters["bins"] if b["supported"]]
        covered = {b["N_rpm"] for b in supported}
        return bool(supported) and set(truth.get("covered_rpm", hidden)) <= covered and all(
            abs(b["correction_pct"] - hidden.get(b["N_rpm"], 0.0)) <= 1.0 for b in supported)
