"""The feedforward check of closed-loop data: the feedback share u_fb = wg_dc - u_ff (% duty) per map node.

Each steady sample needed its logged duty plus the remaining error through the plant's local gain
(analysis.steady), whatever the ECU's controller; on target, a node with too few of them (right after the
spool) takes the share the calibration's controller needs on the model (analysis.closed_loop).
"""

from dataclasses import dataclass

import numpy as np

from ecuboost.analysis import closed_loop, steady, validation
from ecuboost.analysis.effects import BLOCK_S
from ecuboost.analysis.replay import plant_on_record
from ecuboost.analysis.submodel import Submodel
from ecuboost.plant import load_plant_parameters

ON_TARGET = "on target"
OFF_TARGET = "off target"
Z_95 = 1.96
"""Two-sided 95 % normal quantile."""


@dataclass
class FeedforwardModel(Submodel):
    """Feedback share u_fb (% duty): the map's correction per node, bilinear, plus what an exact map needs."""

    TOLERANCE_KPA = 3.0
    """Largest |p_ref - p_ic| (kPa) of an on-target sample."""
    ON_TARGET_S = 1.0
    """Time on target (s) before a sample counts."""
    EDGE_PCT = 0.5
    """Distance (% duty) to a duty limit or cap of a saturated sample."""
    N_STEP_RPM = 250.0
    P_REF_STEP_KPA = 10.0
    """Cells (rpm, kPa) of the feedforward grid without a calibration."""

    ON_TARGET_SHARE = 0.5
    HELD_KPA = 1.0
    """On target: ON_TARGET_SHARE of the steady samples on target, median |p_ref - p_ic| within this (kPa)."""
    START_S = 2.0
    """Start (s) of a record that is not steady off target (the model's run starts from a warm-up)."""
    BEHIND_KPA = 5.0
    """Model boost this far (kPa) from its steady value: a transient."""
    AFTER_SPOOL_S = 1.0
    """Time (s) after a spool phase that is not steady."""
    STEP_WINDOW_S = 0.3
    REF_STEP_KPA = 3.0
    THROTTLE_STEP_PCT = 5.0
    """A transient: p_ref moving REF_STEP_KPA (kPa) or the throttle THROTTLE_STEP_PCT (%) within STEP_WINDOW_S (s)."""
    TRANSIENT_S = 1.0
    """Time (s) after a transient that is not steady."""
    MAX_ERROR_KPA = 30.0
    """Largest |p_ref - p_ic| (kPa) converted to duty off target."""
    SCALE_START_S = 4.0
    """Start (s) of a record left out of its sensitivity: the model's run still forgets its warm-up."""
    QUIET_KPA_PER_S = 2.0
    """Fastest model boost (kPa/s) of a quasi-steady sample for the record's sensitivity."""
    MAX_GAIN_SD = 0.5
    """Largest relative uncertainty (1 sigma) of the local gain: a record that cannot tell its gain."""
    OWN_NODE_S = 1.0
    """Samples (s) a supported node needs; on target a node with fewer steady ones takes the model's closed loop."""

    calibration: object = None
    plant: object = None
    plant_given: bool = False
    """Whether ``plant`` is the analysed --model."""

    def __post_init__(self):
        """Masks, duty cap, grid and bilinear weights per sample, the needed duty and which samples use the loop."""
        d = self.data
        self.u_lo, self.u_hi = (0.0, 100.0) if self.calibration is None else (self.calibration.u_lo,
                                                                             self.calibration.u_hi)
        self.cap = duty_cap(d["wg_dc"], self.u_hi)
        self.N_axis, self.p_ref_axis = self.grid()
        self.nodes, self.weights = grid_weights(d["N"], d["p_ref"], self.N_axis, self.p_ref_axis)
        self.bins = nearest_nodes(d["N"], d["p_ref"], self.N_axis, self.p_ref_axis)
        self.scheme = validation.per_operating_point(self.scheme, d)
        self.steady_samples = self.steady_mask()
        steady_rows = self.steady_samples & d.valid
        on = self.on_target()[steady_rows]
        held = on.size and np.median(np.abs(d["p_ref"] - d["p_ic"])[steady_rows]) <= self.HELD_KPA
        self.path = ON_TARGET if held and np.mean(on) >= self.ON_TARGET_SHARE else OFF_TARGET
        self.map_sd = None
        self.scale, self.scale_se = 0.0, np.inf
        self.moved, self.gain, self.curvature = self.needed_duty()
        self.own = self.own_samples()
        self.looped = self.loop_samples(self.own)
        super().__post_init__()
        self.responses = {}
        self.exact, self.used_nodes, self.held_nodes, self.loop_share = None, (), 0, np.zeros(len(d))
        self.needed = np.where(self.usable & ~self.looped, self.curvature - self.moved, 0.0)
        if self.looped.any():
            self.loop_share = self.needed_share()
            self.needed[self.looped] = self.loop_share[self.looped]

    def needed_share(self):
        """Feedback share (% duty) the record needs with a map matched to the model (0 without --cal)."""
        d = self.data
        if self.calibration is None or "throttle" not in d:
            return np.zeros(len(d))
        self.plant = self.plant or load_plant_parameters()
        used = self.nodes[d.valid][self.weights[d.valid] > 0.0]
        nodes = np.unique(used)
        throttle = {int(n): float(np.median(d["throttle"][d.valid & (self.bins == n)]))
                    if np.any(d.valid & (self.bins == n)) else float(np.median(d["throttle"][d.valid])) for n in nodes}
        p_amb, T_amb = float(np.median(d["p_amb"][d.valid])), float(np.median(d["T_amb"][d.valid]))
        self.exact, held = closed_loop.matched_map(self.plant, self.calibration, nodes, throttle, p_amb, T_amb)
        self.used_nodes, self.held_nodes = nodes, held
        return closed_loop.needed_share(self.plant, self.exact, d, d.records())

    def describe_needed(self):
        """How the needed share was found: {'source', 'nodes_held', 'nodes_at_limit', 'rms_pct'} (% duty)."""
        if self.exact is None:
            return {"source": "none: no calibration (--cal) to run the ECU's controller on the model", "nodes_held": 0,
                    "nodes_at_limit": 0, "rms_pct": 0.0}
        rms = float(np.sqrt(np.mean(self.needed[self.looped] ** 2))) if self.looped.any() else 0.0
        return {"source": "the model's closed loop on the calibration's controller", "nodes_held": self.held_nodes,
                "nodes_at_limit": len(self.used_nodes) - self.held_nodes, "rms_pct": rms}

    def response(self, shift_pct):
        """Share (0..1) of a map error of shift_pct (%) the feedback share shows per sample (memoised)."""
        if self.exact is None:
            return np.ones(len(self.data))
        if shift_pct not in self.responses:
            shown = closed_loop.response(self.plant, self.exact, self.used_nodes, self.data, self.data.records(),
                                         self.loop_share, shift_pct)
            self.responses[shift_pct] = np.where(self.looped, shown, 1.0)
        return self.responses[shift_pct]

    def grid(self):
        """(N axis rpm, p_ref axis kPa) of the feedforward corrections."""
        if self.calibration is not None:
            return np.asarray(self.calibration.ff_N, float), np.asarray(self.calibration.ff_p_ref, float)
        d = self.data

        def axis(x, step):
            """Multiples of step covering x."""
            return np.arange(np.floor(x.min() / step), np.ceil(x.max() / step) + 1.0) * step

        return axis(d["N"], self.N_STEP_RPM), axis(d["p_ref"], self.P_REF_STEP_KPA)

    def on_target(self):
        """Samples with boost within TOLERANCE_KPA of p_ref for the last ON_TARGET_S seconds."""
        d = self.data
        near = np.abs(d["p_ref"] - d["p_ic"]) <= self.TOLERANCE_KPA
        start = np.where(near & ~np.r_[False, near[:-1]], np.arange(len(d)), 0)
        since = d["t"] - d["t"][np.maximum.accumulate(start)]
        return near & (since >= self.ON_TARGET_S)

    def spooling(self):
        """Samples with the duty at its cap and boost below target: the turbo still spooling."""
        d = self.data
        return (d["wg_dc"] >= self.cap - self.EDGE_PCT) & (d["p_ic"] < d["p_ref"] - self.TOLERANCE_KPA)

    def restriction(self):
        """Usable samples: the settled steady ones, and the loop's where an on-target node has too few of them."""
        return self.own | self.looped

    def own_samples(self):
        """Valid settled steady samples at most MAX_ERROR_KPA off target whose needed duty is in reach."""
        d = self.data
        error = np.abs(d["p_ref"] - d["p_ic"]) <= self.MAX_ERROR_KPA
        return super().restriction() & d.valid & self.steady_samples & np.isfinite(self.moved) & error & self.settled()

    def loop_samples(self, own):
        """On target, on-target samples off the duty limits of the nodes with under OWN_NODE_S (s) of ``own``."""
        d = self.data
        if self.path == OFF_TARGET:
            return np.zeros(len(d), bool)
        count = np.bincount(self.bins[own], minlength=self.N_axis.size * self.p_ref_axis.size)
        short = count[self.bins] / (d.fs_hz * max(float(np.mean(d.valid)), 1e-9)) < self.OWN_NODE_S
        return super().restriction() & d.valid & ~own & short & self.on_target() & self.off_limits()

    def off_limits(self):
        """Samples with the duty more than EDGE_PCT (%) from its limits and cap, and no logged fault."""
        d = self.data
        inside = (d["wg_dc"] > self.u_lo + self.EDGE_PCT) & (d["wg_dc"] < self.cap - self.EDGE_PCT)
        return inside & ((d["fault"] == 0) if "fault" in d else True)

    def steady_mask(self):
        """Samples off the duty limits and cap, no fault, clear of spool phases and transients."""
        d = self.data
        window = max(int(round(self.STEP_WINDOW_S * d.fs_hz)), 1)
        moving = moved_by(d["p_ref"], window) > self.REF_STEP_KPA
        if "throttle" in d:
            moving |= moved_by(d["throttle"], window) > self.THROTTLE_STEP_PCT
        return (self.off_limits() & ~within_after(d["t"], self.spooling(), self.AFTER_SPOOL_S)
                & ~within_after(d["t"], moving, self.TRANSIENT_S))

    def needed_duty(self):
        """Off target, per sample: duty (%) the remaining error needs, the gain (kPa/%) and curvature (%).

        The error less self.behind (kPa, the model's boost behind its steady value); the model's gain scaled by the
        record's own sensitivity.
        """
        d = self.data
        use = self.steady_samples & d.valid
        rows = np.flatnonzero(use) if use.any() else np.arange(len(d))
        median = (lambda name, default: float(np.median(d[name][rows])) if name in d else default)
        N, duty = d["N"][rows], d["wg_dc"][rows]
        speeds = np.union1d(np.arange(np.floor(N.min() / self.N_STEP_RPM), np.ceil(N.max() / self.N_STEP_RPM) + 1)
                            * self.N_STEP_RPM, self.N_axis[np.unique(self.nodes[rows] // self.p_ref_axis.size)])
        self.plant = self.plant or load_plant_parameters()
        self.steady_boost = steady.steady_map(self.plant, speeds[speeds > 0.0], self.u_lo, self.u_hi,
                                              median("throttle", 100.0), median("p_amb", 101.3), median("T_amb", 298.0))
        moved, gain, self.map_sd = (np.full(len(d), np.nan) for _ in range(3))
        self.behind = np.zeros(len(d))
        model = self.model_boost()[rows]
        self.behind[rows] = self.steady_boost.boost(N, duty) - model
        error = d["p_ref"][rows] - d["p_ic"][rows]
        needed, secant = steady.needed_duty(self.steady_boost, N, duty, error - self.behind[rows])
        quiet = np.abs(np.gradient(model, d["t"][rows])) <= self.QUIET_KPA_PER_S if rows.size > 1 else False
        fit = (self.settled()[rows] & np.isfinite(needed) & (np.abs(error) <= self.MAX_ERROR_KPA) & quiet
               & (d.since_record_start()[rows] >= self.SCALE_START_S))
        self.scale, self.scale_se = steady.record_scale(
            d["t"][rows][fit], d["p_ic"][rows][fit], model[fit],
            self.steady_boost.boost(N[fit], np.full(fit.sum(), self.u_lo)), BLOCK_S)
        moved[rows] = (needed - duty) / (1.0 + self.scale)
        gain[rows] = secant * (1.0 + self.scale)
        ends = [steady.interpolation_error(self.steady_boost, N, x) for x in (duty, np.where(np.isfinite(needed),
                                                                                            needed, duty))]
        self.map_sd[rows] = np.abs(ends[1] - ends[0]) / gain[rows]
        return moved, gain, self.model_curvature(rows)

    def settled(self):
        """Samples START_S (s) into their record whose model boost is within BEHIND_KPA of its steady value."""
        return (self.data.since_record_start() >= self.START_S) & (np.abs(self.behind) <= self.BEHIND_KPA)

    def model_boost(self):
        """p_ic (kPa) of the plant model run open loop on the record's logged inputs."""
        return plant_on_record(self.plant, self.data, ("p_ic_true",))["p_ic_true"]

    def model_curvature(self, rows):
        """Model's steady duty (%) holding p_ref at ``rows`` less its bilinear value from the nodes."""
        d, ny = self.data, self.p_ref_axis.size
        out = np.zeros(len(d))
        at_sample = self.steady_boost.duty_for(d["N"][rows], d["p_ref"][rows])
        nodes = np.unique(self.nodes[rows])
        at_node = np.full(self.N_axis.size * ny, np.nan)
        at_node[nodes] = self.steady_boost.duty_for(self.N_axis[nodes // ny], self.p_ref_axis[nodes % ny])
        weights = self.weights[rows]  # a node of weight 0 counts not even when beyond reach (NaN)
        interpolated = np.sum(np.where(weights > 0.0, at_node[self.nodes[rows]], 0.0) * weights, axis=1)
        kappa = at_sample - interpolated
        out[rows] = np.where(np.isfinite(kappa), kappa, 0.0)
        return out

    def gain_sd(self, rows):
        """Standard deviation (% duty) the gain puts on each sample of ``rows`` (0 on the loop's samples)."""
        relative = min(self.scale_se / (1.0 + self.scale), self.MAX_GAIN_SD)
        sd = np.hypot(np.abs(self.moved[rows]) * relative, self.map_sd[rows])
        return np.where(self.looped[rows] | ~np.isfinite(sd), 0.0, sd)

    def describe_path(self):
        """How the needed duty was found: {'path', 'gain_source', ...}; the loop's nodes and share where it ran."""
        rows = self.usable & ~self.looped
        gains = {self.node_name(n): float(np.median(self.gain[rows & (self.bins == n)]))
                 for n in np.unique(self.bins[rows])}
        model = "the model given (--model)" if self.plant_given else "the shipped plant"
        relative = min(self.scale_se / (1.0 + self.scale), self.MAX_GAIN_SD)
        source = (f"{model} scaled by the record's own duty-boost sensitivity (x{1.0 + self.scale:.3f})"
                  if relative < self.MAX_GAIN_SD else f"{model} (the record does not tell its own duty-boost sensitivity)")
        out = {"path": self.path, "gain_source": source, "gain_kPa_per_pct": gains, "gain_scale": float(self.scale),
               "gain_ci95_share": Z_95 * relative,
               "map_error_pct_median": float(np.median(self.map_sd[rows])) if rows.any() else 0.0,
               "error_kPa_rms": float(np.sqrt(np.mean((self.data["p_ref"] - self.data["p_ic"])[rows] ** 2)))
               if rows.any() else 0.0, "steady_samples": int(np.count_nonzero(rows)),
               "closed_loop_nodes": [self.node_name(n) for n in np.unique(self.bins[self.looped])]}
        if self.looped.any():
            out["needed_share"] = self.describe_needed()
        return out

    def node_name(self, node):
        """'N rpm, p_ref kPa' of the flat grid index ``node``."""
        i, j = divmod(int(node), self.p_ref_axis.size)
        return f"{self.N_axis[i]:g} rpm, {self.p_ref_axis[j]:g} kPa"

    def unsensed(self, model):
        """Predicted feedback share (% duty): the needed share plus the shown correction, bilinear."""
        if model.ff_correction is None:
            return self.needed
        shown = self.response(closed_loop.shift_for(model.ff_correction))
        return self.needed + shown * np.sum(np.ravel(model.ff_correction)[self.nodes] * self.weights, axis=1)

    def predict(self, model):
        """Predicted feedback share (% duty); it has no sensor."""
        return self.unsensed(model)


def duty_cap(wg_dc, u_hi, share=0.02):
    """Highest duty (%) held by at least ``share`` of the samples (a cap below u_hi), else u_hi."""
    top = float(np.max(wg_dc))
    if top < u_hi - 0.5 and np.mean(wg_dc >= top - 0.1) >= share:
        return top
    return u_hi


def nearest_nodes(x, y, x_axis, y_axis):
    """Flat index of the grid node nearest to each point (x, y), per axis."""
    i = np.abs(np.asarray(x)[:, None] - x_axis[None, :]).argmin(axis=1)
    j = np.abs(np.asarray(y)[:, None] - y_axis[None, :]).argmin(axis=1)
    return i * y_axis.size + j


def grid_weights(x, y, x_axis, y_axis):
    """Flat node indices (n, 4) and bilinear weights (n, 4) of the points (x, y), clamped."""
    def cell(v, axis):
        """Lower node index and fraction towards the upper one of v on ``axis`` (clamped)."""
        if axis.size == 1:
            return np.zeros(v.size, dtype=np.int64), np.zeros(v.size)
        i = np.clip(np.searchsorted(axis, v, side="right") - 1, 0, axis.size - 2)
        return i, np.clip((v - axis[i]) / (axis[i + 1] - axis[i]), 0.0, 1.0)

    i, fx = cell(x, x_axis)
    j, fy = cell(y, y_axis)
    i1, j1 = np.minimum(i + 1, x_axis.size - 1), np.minimum(j + 1, y_axis.size - 1)
    ny = y_axis.size
    nodes = np.column_stack([i * ny + j, i * ny + j1, i1 * ny + j, i1 * ny + j1])
    weights = np.column_stack([(1 - fx) * (1 - fy), (1 - fx) * fy, fx * (1 - fy), fx * fy])
    return nodes, weights


def moved_by(x, window):
    """|x[i] - x[i - window]| per sample (units of x), 0 for the first ``window``."""
    out = np.zeros(x.size)
    if x.size > window:
        out[window:] = np.abs(x[window:] - x[:-window])
    return out


def within_after(t_s, mask, seconds):
    """Samples at or up to ``seconds`` (s) after a sample of ``mask``."""
    index = np.where(mask, np.arange(mask.size), -1)
    last = np.maximum.accumulate(index)
    return (last >= 0) & (t_s - t_s[np.maximum(last, 0)] <= seconds)
