"""Effects on wg_pos: position_dynamics, gain_error (also boost), parameter_drift."""

import numpy as np
from scipy.optimize import least_squares

from ecuboost.analysis.effects import (MIN_CONFIDENCE, MIN_GAIN, Effect, Finding, block_means, bootstrap_confidence,
                                       record_view, register)
from ecuboost.analysis.model import Drift
from ecuboost.analysis.sensing import gain_reference, pulsation_term, sensor_lag
from ecuboost.plant.parameters import SLOW_DIRECTIONS

ALTERNATIONS = 3
"""Rounds of gain and free-parameter fits of gain_error."""
SLOW_WINDOW_S = 5.0
"""Window (s) of the centred moving average of a slow signal."""
SLOW_SHARE = 0.05
"""Largest share of a slow signal's variance that its moving average leaves."""
DRIFT_SCALES = {"p0": 10.0, "k": 0.2}
"""Typical change over a record of each drifting parameter (kPa, ratio): the least-squares scale."""
DRIFT_LARGE = {"p0": 1.0, "k": 0.03}
"""Smallest change over the record that counts (kPa, ratio)."""


def median_dynamics(sub, model):
    """(T_s s, beta) of eq 2.6 at the median speed."""
    N = float(np.median(sub.data["N"]))
    return float(np.interp(N, model.dyn_N, model.dyn_T)), float(np.interp(N, model.dyn_N, model.dyn_beta))


def with_position_dynamics(model, T_open_s, T_close_s, beta, slow_share=0.0, slow_T_s=1.0, slow_direction="both"):
    """``model`` with speed-independent eq 2.6 (T s, beta) and slow mode (share, s, direction)."""
    return model.with_dynamics(T_open_s, beta).replace(close_ratio=float(T_close_s / T_open_s),
                                                       slow_share=float(slow_share), slow_T_s=float(slow_T_s),
                                                       slow_direction=slow_direction)


FAST_BOUNDS = ([0.005, 0.005, 0.0, -60.0], [2.0, 4.0, 10.0, 60.0])
"""Bounds of T_open (s), T_close (s), beta, dp0 (kPa)."""
SLOW_BOUNDS = ([0.0, 0.3], [0.8, 20.0])
"""Bounds of the slow mode's share and time constant (s)."""
SLOW_SETTLES = 3.0
"""The slow time constant stays under the record's span over this; a slower mode is a gain or a drift."""


def slow_bounds(sub):
    """Slow mode (share, T s) bounds on ``sub``'s record."""
    t = sub.data["t"]
    return SLOW_BOUNDS[0], [SLOW_BOUNDS[1][0], max(SLOW_BOUNDS[0][1] * 2.0,
                                                   min(SLOW_BOUNDS[1][1], float(t[-1] - t[0]) / SLOW_SETTLES))]
ORDER_BLOCKS = 12
"""Contiguous training blocks dealt alternately into the two halves that select the dynamics' order."""
ORDER_BLOCK_S = 1.0
"""Shortest order block (s): a short record still deals most of its transients into both halves."""


def static_free(sub, model):
    """(names, lower, upper) of the path's free static parameters besides dp0 (u_max %, supply_scale on a duty ->
    position path): fitted with the dynamics, or they take up a slow mode before it is tried."""
    names, _, lower, upper = sub.free_parameters(model)
    keep = [i for i, name in enumerate(names) if name != "dp0_kPa"]
    return [names[i] for i in keep], [lower[i] for i in keep], [upper[i] for i in keep]


def dynamics_fit(sub, model, mask, start, slow, symmetric=False, hold_dp0=False):
    """(x, model) fit on ``mask``, x = (T_open, T_close, beta, dp0 [, share, T_slow], static_free...); ``slow`` False
    or direction; ``symmetric`` ties T_close to T_open, ``hold_dp0`` keeps dp0 and static_free."""
    names, static_lower, static_upper = static_free(sub, model)
    n = 6 if slow else 4

    def trial(x):
        fields = dict(zip(names, map(float, x[n:])), dp0_kPa=float(x[3]))
        return with_position_dynamics(model, *x[:3], *((*x[4:n], slow) if slow else ())).replace(**fields)

    lower, upper = FAST_BOUNDS
    if slow:
        slow_lower, slow_upper = slow_bounds(sub)
        lower, upper = lower + slow_lower, upper + slow_upper
    lower, upper = lower + static_lower, upper + static_upper
    start = list(start[:n]) + [getattr(model, name) for name in names]
    x = np.clip(np.asarray(start, dtype=float), np.asarray(lower) + 1e-9, np.asarray(upper) - 1e-9)
    free = [i for i in range(len(lower)) if not (symmetric and i == 1) and not (hold_dp0 and (i == 3 or i >= n))]

    def full(y):
        out = x.copy()
        out[free] = y
        if symmetric:
            out[1] = out[0]
        return out

    fit = least_squares(lambda y: sub.fit_residual(trial(full(y)), mask), x[free],
                        bounds=(np.asarray(lower)[free], np.asarray(upper)[free]), diff_step=1e-3, max_nfev=60)
    return full(fit.x)[:n], trial(full(fit.x))


def order_halves(sub):
    """Two masks of alternating training blocks."""
    t = sub.data["t"]
    span = float(t[-1] - t[0])
    block = np.floor((t - t[0]) / max(ORDER_BLOCK_S, span / ORDER_BLOCKS)).astype(np.int64)
    first = (block % 2) == 0
    return sub.train & first, sub.train & ~first


def unseen_half_residual(sub, model, start, slow, symmetric):
    """Residual on each order half of the fit on the other; None under 20 samples."""
    r = np.zeros(len(sub.data))
    halves = order_halves(sub)
    for fit_on, judge_on in (halves, halves[::-1]):
        if fit_on.sum() < 20 or judge_on.sum() < 20:
            return None
        r[judge_on] = sub.residual(dynamics_fit(sub, model, fit_on, start, slow, symmetric, True)[1])[judge_on]
    return r


def richer_supported(sub, r_simple, r_rich):
    """(supported, evidence): richer dynamics lower the unseen-half error by MIN_GAIN at MIN_CONFIDENCE."""
    if r_simple is None or r_rich is None:
        return False, {}
    mse_simple, mse_rich = float(np.mean(r_simple[sub.train] ** 2)), float(np.mean(r_rich[sub.train] ** 2))
    confidence = bootstrap_confidence(block_means(r_simple ** 2 - r_rich ** 2, sub.data["t"], sub.train))
    gain = 1.0 - mse_rich / mse_simple if mse_simple > 0 else 0.0
    evidence = {"simpler_mse": mse_simple, "richer_mse": mse_rich, "relative_gain": gain, "confidence": confidence}
    return gain >= MIN_GAIN and confidence >= MIN_CONFIDENCE, evidence


def better_by_min_gain(sse_rich, sse_simple):
    """Whether a richer fit lowers the training sse by MIN_GAIN (else unseen data cannot)."""
    return sse_rich <= (1.0 - MIN_GAIN) * sse_simple


@register
class PositionDynamics(Effect):
    """Eq 2.6 per direction (T s, beta) and a slow first-order mode (share, T s, direction)."""

    name = "position_dynamics"
    signals = ("wg_pos",)

    def estimate(self, sub, model):
        """Eq 2.6 fit, enriched (opening/closing, slow mode) while richer_supported; a fold refits the chosen order."""
        whole = record_view(sub)
        if whole is not None:
            found = self.estimate(whole, model)
            p = found.parameters
            evidence = found.evidence
            slow, symmetric = evidence["modes"] == 2 and evidence["slow_direction"], not evidence["opening_closing"]
            x0 = [p["T_open_s"], p["T_close_s"], p["beta"], found.after.dp0_kPa, p["slow_share"], p["slow_T_s"]]
            static = {name: getattr(found.after, name) for name in static_free(sub, model)[0]}
            x, after = dynamics_fit(sub, model.replace(**static), sub.train, x0[:6 if slow else 4], slow, symmetric)
            return self.found(sub, np.append(x, [0.0, 1.0]) if not slow else x, after, evidence)
        T0, beta0 = median_dynamics(sub, sub.nominal)
        starts = [(T0, beta0)] + [(T0 * f, b) for f in (0.3, 0.5, 0.7, 1.0, 1.4, 2.0, 2.8)
                                  for b in (0.8, 1.3, 1.8, 2.5, 3.5)]
        sse = [sub.fit_error(with_position_dynamics(model, T, T, b)) for T, b in starts]
        T_start, beta_start = starts[int(np.argmin(sse))]
        x_fast, after = dynamics_fit(sub, model, sub.train, [T_start, T_start, beta_start, model.dp0_kPa], False,
                                     True)
        sse_fast = sub.fit_error(after)
        order = {"training_sse_one_time_constant": sse_fast}
        symmetric, r_fast = True, None
        x_two, two = dynamics_fit(sub, after, sub.train, x_fast, False)
        order["training_sse_opening_closing"] = sub.fit_error(two)
        if better_by_min_gain(order["training_sse_opening_closing"], sse_fast):
            r_fast = unseen_half_residual(sub, after, x_fast, False, True)
            asymmetric, selection = richer_supported(sub, r_fast, unseen_half_residual(sub, two, x_two, False, False))
            order["opening_closing"] = selection
            if asymmetric:
                symmetric, x_fast, after, sse_fast, r_fast = False, x_two, two, order["training_sse_opening_closing"], None
        slow, x_slow, two = self.slow_mode(sub, after, x_fast, T_start, symmetric, r_fast, order)
        evidence = {"nominal_T_s": T0, "nominal_beta": beta0, "modes": 2 if slow else 1,
                    "opening_closing": not symmetric, "slow_direction": slow or "both", "order_selection": order}
        return self.found(sub, x_slow if slow else np.append(x_fast, [0.0, 1.0]), two if slow else after, evidence)

    def slow_mode(self, sub, after, x_fast, T_start, symmetric, r_fast, order):
        """(direction or False, x, model) of the best slow mode on x_fast."""
        taus = [min(tau, slow_bounds(sub)[1][1]) for tau in (0.6, 1.5, 4.0)]
        refit = sub.fit_free if static_free(sub, after)[0] else (lambda trial: trial)

        def tried(starts):
            """(training sse, model) of each start, the free static parameters refitted where the path has them."""
            models = [refit(with_position_dynamics(after, *start)) for start in starts]
            return [sub.fit_error(m) for m in models], models

        starts = [(*x_fast[:3], w, tau, way) for way in SLOW_DIRECTIONS for w in (0.15, 0.3) for tau in taus]
        sse, models = tried(starts)
        modes = [min((e, start[3:]) for e, start in zip(sse, starts) if start[5] == way)[1] for way in SLOW_DIRECTIONS]
        grid = [(T_start * f, T_start * f * ratio, b, *mode) for mode in modes for f in (0.7, 1.0, 1.4, 2.0)
                for b in (1.3, 1.8, 2.5) for ratio in {1.0, x_fast[1] / x_fast[0]}]
        starts += grid
        sse, models = [a + b for a, b in zip((sse, models), tried(grid))]
        order["training_sse_best_slow_start"] = min(sse)
        if not better_by_min_gain(min(sse), sub.fit_error(after)):  # a slow mode must help from one start already
            return False, None, None
        best_start = int(np.argmin(sse))
        *best, way = starts[best_start]
        base = models[best_start]
        x_slow, two = dynamics_fit(sub, base, sub.train, best[:3] + [base.dp0_kPa] + best[3:], way, symmetric)
        order["training_sse_two_modes"] = sub.fit_error(two)
        if not better_by_min_gain(order["training_sse_two_modes"], sub.fit_error(after)):
            return False, None, None
        if r_fast is None:
            r_fast = unseen_half_residual(sub, after, x_fast, False, symmetric)
        slow, order["slow_mode"] = richer_supported(sub, r_fast, unseen_half_residual(sub, two, x_slow, way,
                                                                                     symmetric))
        return (way if slow else False), x_slow, two

    def found(self, sub, x, after, evidence):
        """Finding of x = (T_open, T_close, beta, dp0, share, T_slow)."""
        T0, beta0 = evidence["nominal_T_s"], evidence["nominal_beta"]
        parameters = {"T_open_s": float(x[0]), "T_close_s": float(x[1]), "beta": float(x[2]),
                      "slow_share": float(x[4]), "slow_T_s": float(x[5]),
                      "slow_direction": evidence["slow_direction"] if x[4] > 0 else "both"}
        large = (parameters["slow_share"] > 0 or abs(x[0] - T0) >= 0.2 * T0 or abs(x[1] - T0) >= 0.2 * T0
                 or abs(x[2] - beta0) >= 0.3)
        return Finding(self.name, sub.signal, parameters, after, evidence, bool(large))

    def change(self, model, parameters, cols):
        return with_position_dynamics(model, parameters["T_open_s"], parameters["T_close_s"], parameters["beta"],
                                      parameters["slow_share"], parameters["slow_T_s"],
                                      parameters.get("slow_direction", "both"))

    def reported(self, finding):
        """Parameters, slow mode in words."""
        p = finding.parameters
        if p["slow_share"] <= 0:
            return p
        way = "" if p["slow_direction"] == "both" else f" {p['slow_direction']}"
        return dict(p, slow_mode=f"slow{way} mode, share {p['slow_share']:.2f}, tau {p['slow_T_s']:.2g} s")


GAIN_RANGE = (0.2, 5.0)
"""Gain ratio bounds of both fits: beyond them, or inverted, the path is not one the model describes."""


@register
class GainError(Effect):
    """Gain ratio off: of the position (k of eq 2.1) or of boost (rise of p_ic/p_im above p_amb)."""

    name = "gain_error"
    signals = ("wg_pos", "p_ic", "p_im")

    def knob(self, signal):
        """Plant knob actuator.gain_ratio (position only)."""
        return ("actuator.gain_ratio", "gain_ratio") if signal == "wg_pos" else None

    def estimate(self, sub, model):
        """Position: gain ratio and dp0 with the free parameters. Boost: least-squares measured/modelled rise."""
        if sub.signal != "wg_pos":
            return self.boost_gain(sub, model)
        after = model
        for _ in range(ALTERNATIONS):
            after = sub.fit(after, ("gain_ratio", "dp0_kPa"), [after.gain_ratio, after.dp0_kPa],
                            [GAIN_RANGE[0], -60.0], [GAIN_RANGE[1], 60.0])
            after = sub.fit_free(after)
        ratio = after.gain_ratio / sub.nominal.gain_ratio
        evidence = {"nominal_gain_ratio": sub.nominal.gain_ratio}
        return Finding(self.name, sub.signal, {"gain_ratio": ratio}, after, evidence, abs(ratio - 1.0) >= 0.03)

    def boost_gain(self, sub, model):
        """Boost gain Finding of ``sub.signal`` within GAIN_RANGE."""
        d, signal = sub.data, sub.signal
        sensor = model.sensor(signal)
        ref = gain_reference(signal, d) * np.ones(len(d))
        rise = sensor_lag(d["t"], sub.unsensed(model) - ref, sensor.lag_s)
        offset = sensor_lag(d["t"], ref + sensor.bias, sensor.lag_s) + pulsation_term(d, sensor.pulsation)
        a, b = rise[sub.train], (d[signal] - offset)[sub.train]
        gain = float(np.dot(a, b) / np.dot(a, a)) if np.dot(a, a) > 0 else 1.0
        nominal = sub.nominal.sensor(signal).gain
        gain = float(np.clip(gain, GAIN_RANGE[0] * nominal, GAIN_RANGE[1] * nominal))
        after = model.with_sensor(signal, gain=gain)
        ratio = gain / nominal
        evidence = {"reference": "p_amb", "mean_rise_kPa": float(np.mean(a))}
        return Finding(self.name, signal, {"gain_ratio": ratio}, after, evidence, abs(ratio - 1.0) >= 0.03)

    def change(self, model, parameters, cols):
        """Model with this gain_ratio or boost gain."""
        signal = parameters.get("sensor", "wg_pos")
        if signal != "wg_pos":
            return model.with_sensor(signal, gain=parameters["gain_ratio"])
        return model.replace(gain_ratio=parameters["gain_ratio"])


def drifted(model, parameter, signal, cols, change_over_record, dp0_kPa):
    """``model`` whose p0 or k changes by change_over_record across ``signal``'s range."""
    s = cols[signal]
    drift = Drift(parameter, signal, float(np.mean(s)), change_over_record / float(np.ptp(s)))
    return model.replace(drift=drift, dp0_kPa=dp0_kPa)


def is_slow(x, fs_hz, window_s=SLOW_WINDOW_S, share=SLOW_SHARE):
    """Whether x's window_s (s) moving average leaves at most ``share`` of its variance."""
    total = float(np.var(x))
    if total <= 0.0 or np.ptp(x) <= 1e-9 * max(1.0, float(np.max(np.abs(x)))):
        return False
    m = max(1, int(round(window_s * fs_hz)))
    if x.size < 2 * m:
        return False
    kernel = np.ones(m) / m
    smooth = np.convolve(x, kernel, mode="same") / np.convolve(np.ones(x.size), kernel, mode="same")
    return float(np.var(x - smooth)) <= share * total


def slow_signals(sub):
    """Time and slow measured signals outside the path."""
    d = sub.data
    path = set(sub.inputs) | {sub.signal} | set(sub.through)
    return [name for name in d.columns if name not in path and (name == "t" or is_slow(d[name], d.fs_hz))]


@register
class ParameterDrift(Effect):
    """Opening pressure p0 (kPa) or gain k linear in a measured slow signal."""

    name = "parameter_drift"
    signals = ("wg_pos",)

    def estimate(self, sub, model):
        """Least-error drift over all parameters and slow signals; a fold re-estimates that pair."""
        d = sub.data
        whole = record_view(sub)
        if whole is not None:
            found = self.estimate(whole, model)
            if found is None:
                return None
            parameter, signal = found.parameters["parameter"], found.parameters["signal"]
            _, total, after = self.fit(sub, model, parameter, signal)
            return self.found(sub, parameter, signal, total, after, found.evidence)
        fits = [(*self.fit(sub, model, parameter, signal), parameter, signal) for signal in slow_signals(sub)
                for parameter in DRIFT_SCALES]
        if not fits:
            return None
        fits.sort(key=lambda f: f[0])
        best, total, after, parameter, signal = fits[0]
        others = {f"{p} with {s}": sse / max(best, 1e-12) for sse, _, _, p, s in fits[1:]}
        evidence = {"signal_range": float(np.ptp(d[signal])), "tried": sorted({f[4] for f in fits}),
                    "training_sse_over_best": others}
        return self.found(sub, parameter, signal, total, after, evidence)

    def fit(self, sub, model, parameter, signal):
        """(training sse, change over record, model) of this drift."""
        def trial(x):
            return drifted(model, parameter, signal, sub.data, x[0], x[1])

        x = least_squares(lambda x: sub.fit_residual(trial(x), sub.train), [0.0, model.dp0_kPa],
                          x_scale=[DRIFT_SCALES[parameter], 2.0], diff_step=1e-3, max_nfev=40).x
        fitted = trial(x)
        return sub.fit_error(fitted), float(x[0]), fitted

    def found(self, sub, parameter, signal, total, after, evidence):
        unit = "kPa" if parameter == "p0" else "ratio"
        parameters = {"parameter": parameter, "signal": signal, "change_over_record": total, "unit": unit}
        return Finding(self.name, sub.signal, parameters, after, evidence, abs(total) >= DRIFT_LARGE[parameter])

    def change(self, model, parameters, cols):
        return drifted(model, parameters["parameter"], parameters["signal"], cols, parameters["change_over_record"],
                       model.dp0_kPa)
