"""Effects on the wastegate position wg_pos: position_dynamics, gain_error (also on boost), parameter_drift."""

import numpy as np
from scipy.optimize import least_squares
from scipy.signal import step

from ecuboost.analysis.effects import Effect, Finding, register, training_sse
from ecuboost.analysis.model import Drift
from ecuboost.analysis.submodels import gain_reference, pulsation_term, sensor_lag
from ecuboost.plant import load_plant_parameters

ALTERNATIONS = 3
"""Rounds of gain and free-parameter fits of gain_error."""
SLOW_WINDOW_S = 5.0
"""Window (s) of the centred moving average that a slow signal follows ..."""
SLOW_SHARE = 0.05
"""... up to this share of its variance (the rest is faster than the window)."""
DRIFT_SCALES = {"p0": 10.0, "k": 0.2}
"""Typical change over a record of each drifting parameter (kPa, ratio): the least-squares scale."""
DRIFT_LARGE = {"p0": 1.0, "k": 0.03}
"""Smallest change over the record that counts (kPa, ratio)."""


def median_dynamics(sub, model):
    """(T_s s, beta) of eq 2.6 in ``model`` at the record's median engine speed."""
    N = float(np.median(sub.data["N"]))
    return float(np.interp(N, model.dyn_N, model.dyn_T)), float(np.interp(N, model.dyn_N, model.dyn_beta))


def step_gap(T_s, beta, T_true, beta_true):
    """Largest difference of the unit-step responses of two eq 2.6 models (scipy), over 10 true time constants."""
    t = np.linspace(0.0, 10.0 * T_true, 2000)
    _, y = step(([beta * T_s, 1.0], [T_s * T_s, 2.0 * T_s, 1.0]), T=t)
    _, y_true = step(([beta_true * T_true, 1.0], [T_true * T_true, 2.0 * T_true, 1.0]), T=t)
    return float(np.max(np.abs(y - y_true)))


@register
class PositionDynamics(Effect):
    """Speed-independent time constant T_s (s) and lead beta of the position dynamics eq 2.6."""

    name = "position_dynamics"
    signals = ("wg_pos",)

    def estimate(self, sub, model):
        """T_s, beta with dp0 refitted: best of a grid around nominal, then least squares."""
        T0, beta0 = median_dynamics(sub, sub.nominal)

        def resid(x):
            """Training residual (%) for T_s, beta, dp0_kPa = x."""
            return sub.residual(model.with_dynamics(x[0], x[1]).replace(dp0_kPa=x[2]))[sub.train]

        starts = [(T0 * f, b) for f in (0.3, 0.5, 0.7, 1.0, 1.4, 2.0, 2.8) for b in (0.8, 1.3, 1.8, 2.5, 3.5)]
        sse = [float(np.sum(resid([T, b, model.dp0_kPa]) ** 2)) for T, b in starts]
        T_start, beta_start = starts[int(np.argmin(sse))]
        fit = least_squares(resid, [T_start, beta_start, model.dp0_kPa], bounds=([0.005, 0.0, -60.0], [2.0, 10.0, 60.0]),
                            diff_step=1e-3, max_nfev=80)
        T, beta, dp0 = (float(v) for v in fit.x)
        after = model.with_dynamics(T, beta).replace(dp0_kPa=dp0)
        large = abs(T - T0) >= 0.2 * T0 or abs(beta - beta0) >= 0.3
        evidence = {"nominal_T_s": T0, "nominal_beta": beta0}
        return Finding(self.name, sub.signal, {"T_s": T, "beta": beta}, after, evidence, large)

    def change(self, model, parameters, cols):
        """Model with speed-independent dynamics T_s (s), beta."""
        return model.with_dynamics(parameters["T_s"], parameters["beta"])

    def draw_signed(self, rng, sign, nominal):
        """T_s 0.4-0.65 or 1.6-2.5 times nominal, beta 0.5-1.2 away from nominal (at least 0.8)."""
        T_nom, beta_nom = float(np.median(nominal.dyn_T)), float(np.median(nominal.dyn_beta))
        factor = rng.uniform(0.4, 0.65) if sign < 0 else rng.uniform(1.6, 2.5)
        return {"T_s": T_nom * factor,
                "beta": max(0.8, beta_nom + float(rng.choice((-1.0, 1.0))) * rng.uniform(0.5, 1.2))}

    def plant_knobs(self, parameters):
        """actuator.dynamics_T_s and actuator.dynamics_beta, the same at every speed of the shipped plant file."""
        n = len(load_plant_parameters().values["actuator.dynamics_N_rpm"])
        return {"actuator.dynamics_T_s": [parameters["T_s"]] * n, "actuator.dynamics_beta": [parameters["beta"]] * n}

    def matches(self, truth, parameters, fs_hz):
        """Unit-step responses of the estimated and true eq 2.6 within 5 % of the step (T and beta trade off)."""
        return step_gap(parameters["T_s"], parameters["beta"], truth["T_s"], truth["beta"]) <= 0.05


@register
class GainError(Effect):
    """Gain off by gain_ratio: of the position (k of eq 2.1) or of boost (the rise of p_ic or p_im above p_amb)."""

    name = "gain_error"
    signals = ("wg_pos", "p_ic", "p_im")

    def knob(self, signal):
        """The plant's actuator.gain_ratio carries the position gain_ratio; a boost gain has no plant knob."""
        return ("actuator.gain_ratio", "gain_ratio") if signal == "wg_pos" else None

    def estimate(self, sub, model):
        """Position: gain ratio with dp0 by least squares, alternating with the submodel's free parameters (u_max too
        on the duty -> position path), reported relative to the nominal ratio. Boost: least-squares ratio of the
        measured to the modelled rise above p_amb, through the sensor's lag."""
        if sub.signal != "wg_pos":
            return self.boost_gain(sub, model)
        after = model
        for _ in range(ALTERNATIONS):
            after = sub.fit(after, ("gain_ratio", "dp0_kPa"), [after.gain_ratio, after.dp0_kPa], [0.2, -60.0],
                            [5.0, 60.0])
            after = sub.fit_free(after)
        ratio = after.gain_ratio / sub.nominal.gain_ratio
        evidence = {"nominal_gain_ratio": sub.nominal.gain_ratio}
        return Finding(self.name, sub.signal, {"gain_ratio": ratio}, after, evidence, abs(ratio - 1.0) >= 0.03)

    def boost_gain(self, sub, model):
        """Finding of the boost gain on the plant output ``sub.signal`` (linear least squares on the training split)."""
        d, signal = sub.data, sub.signal
        sensor = model.sensor(signal)
        ref = gain_reference(signal, d) * np.ones(len(d))
        rise = sensor_lag(d["t"], sub.unsensed(model) - ref, sensor.lag_s)
        offset = sensor_lag(d["t"], ref + sensor.bias, sensor.lag_s) + pulsation_term(d, sensor.pulsation)
        a, b = rise[sub.train], (d[signal] - offset)[sub.train]
        gain = float(np.dot(a, b) / np.dot(a, a)) if np.dot(a, a) > 0 else 1.0
        after = model.with_sensor(signal, gain=gain)
        ratio = gain / sub.nominal.sensor(signal).gain
        evidence = {"reference": "p_amb", "mean_rise_kPa": float(np.mean(a))}
        return Finding(self.name, signal, {"gain_ratio": ratio}, after, evidence, abs(ratio - 1.0) >= 0.03)

    def change(self, model, parameters, cols):
        """Model with position gain ratio gain_ratio, or the boost gain of parameters["sensor"] (p_ic, p_im)."""
        signal = parameters.get("sensor", "wg_pos")
        if signal != "wg_pos":
            return model.with_sensor(signal, gain=parameters["gain_ratio"])
        return model.replace(gain_ratio=parameters["gain_ratio"])

    def draw(self, rng, nominal, signal="wg_pos"):
        """A position gain 15-35 % off, or (``signal`` p_ic, p_im) a boost gain 8-20 % off, either way."""
        if signal == "wg_pos":
            return super().draw(rng, nominal)
        return {"gain_ratio": 1.0 + float(rng.choice((-1.0, 1.0))) * rng.uniform(0.08, 0.2), "sensor": signal}

    def draw_signed(self, rng, sign, nominal):
        """A position gain 15-35 % off either way."""
        return {"gain_ratio": 1.0 + sign * rng.uniform(0.15, 0.35)}

    def plant_knobs(self, parameters):
        """actuator.gain_ratio (a boost gain has no plant knob)."""
        if parameters.get("sensor", "wg_pos") != "wg_pos":
            raise ValueError("a boost gain error has no plant knob")
        return {"actuator.gain_ratio": parameters["gain_ratio"]}

    def matches(self, truth, parameters, fs_hz):
        """Ratio within 0.03."""
        return abs(parameters["gain_ratio"] - truth["gain_ratio"]) <= 0.03


def drifted(model, parameter, signal, cols, change_over_record, dp0_kPa):
    """``model`` whose ``parameter`` (p0 or k) changes by change_over_record over the range of ``signal``."""
    s = cols[signal]
    drift = Drift(parameter, signal, float(np.mean(s)), change_over_record / float(np.ptp(s)))
    return model.replace(drift=drift, dp0_kPa=dp0_kPa)


def is_slow(x, fs_hz, window_s=SLOW_WINDOW_S, share=SLOW_SHARE):
    """Whether x varies and its centred moving average over window_s (s) leaves at most ``share`` of its variance."""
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
    """Measured signals a position parameter may follow: time and every other slowly varying column outside the path."""
    d = sub.data
    path = set(sub.inputs) | {sub.signal} | set(sub.through)
    return [name for name in d.columns if name not in path and (name == "t" or is_slow(d[name], d.fs_hz))]


@register
class ParameterDrift(Effect):
    """Linear dependence of the opening pressure p0 (kPa) or of the gain k on any measured slow signal."""

    name = "parameter_drift"
    signals = ("wg_pos",)

    def estimate(self, sub, model):
        """Drift of every parameter with every slow signal fitted (dp0 refitted); the pair of least error kept."""
        d = sub.data
        fits = []
        for signal in slow_signals(sub):
            for parameter, scale in DRIFT_SCALES.items():
                def trial(x, parameter=parameter, signal=signal):
                    """Model with a drift of x[0] over the signal's range and opening-pressure offset x[1] (kPa)."""
                    return drifted(model, parameter, signal, d, x[0], x[1])

                fit = least_squares(lambda x: sub.residual(trial(x))[sub.train], [0.0, model.dp0_kPa],
                                    x_scale=[scale, 2.0], diff_step=1e-3, max_nfev=40)
                fitted = trial(fit.x)
                fits.append((training_sse(sub, sub.predict(fitted)), parameter, signal, float(fit.x[0]), fitted))
        if not fits:
            return None
        fits.sort(key=lambda f: f[0])
        best, parameter, signal, total, after = fits[0]
        unit = "kPa" if parameter == "p0" else "ratio"
        parameters = {"parameter": parameter, "signal": signal, "change_over_record": total, "unit": unit}
        others = {f"{p} with {s}": sse / max(best, 1e-12) for sse, p, s, _, _ in fits[1:]}
        evidence = {"signal_range": float(np.ptp(d[signal])), "tried": sorted({f[2] for f in fits}),
                    "training_sse_over_best": others}
        return Finding(self.name, sub.signal, parameters, after, evidence, abs(total) >= DRIFT_LARGE[parameter])

    def change(self, model, parameters, cols):
        """Model with the drift of ``parameter`` over the record's range of ``signal``."""
        return drifted(model, parameters["parameter"], parameters["signal"], cols, parameters["change_over_record"],
                       model.dp0_kPa)

    def draw(self, rng, nominal, signals=("t",)):
        """A drift of p0 by 5-10 kPa or of k by 0.12-0.25 either way over the range of one of ``signals``."""
        sign = float(rng.choice((-1.0, 1.0)))
        if len(signals) == 1:
            return {"parameter": "p0", "signal": signals[0], "change_over_record": sign * rng.uniform(5.0, 10.0)}
        signal = str(rng.choice(signals))
        if rng.random() < 0.5:
            return {"parameter": "k", "signal": signal, "change_over_record": sign * rng.uniform(0.12, 0.25)}
        return {"parameter": "p0", "signal": signal, "change_over_record": sign * rng.uniform(5.0, 10.0)}

    def matches(self, truth, parameters, fs_hz):
        """Parameter and signal right, change within 25 %."""
        return (parameters["parameter"] == truth["parameter"] and parameters["signal"] == truth["signal"]
                and abs(parameters["change_over_record"] - truth["change_over_record"])
                <= 0.25 * abs(truth["change_over_record"]))
