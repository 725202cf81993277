"""Effects on the wastegate position wg_pos: position_dynamics, gain_error, parameter_drift."""

import numpy as np
from scipy.optimize import least_squares

from ecuboost.analysis.effects import Finding, training_sse
from ecuboost.analysis.nominal import with_dynamics

DRIFT_SIGNALS = ("t", "T_amb", "p_amb")
"""Slow signals a position parameter may drift with."""


def _median_dynamics(sub, params):
    """Nominal (T_s s, beta) of eq 2.6 at the record's median engine speed."""
    N = float(np.median(sub.data["N"]))
    return float(np.interp(N, params["dyn_N"], params["dyn_T"])), float(np.interp(N, params["dyn_N"], params["dyn_beta"]))


def position_dynamics(sub, params):
    """Speed-independent T_s (s) and beta of eq 2.6 with dp0 refitted: best of a grid, then least squares."""
    T0, beta0 = _median_dynamics(sub, sub.nominal)

    def resid(x):
        """Training residual (%) for T_s, beta, dp0_kPa = x."""
        return sub.residual(dict(with_dynamics(params, x[0], x[1]), dp0_kPa=x[2]))[sub.train]

    starts = [(T0 * f, b) for f in (0.3, 0.5, 0.7, 1.0, 1.4, 2.0, 2.8) for b in (0.8, 1.3, 1.8, 2.5, 3.5)]
    sse = [float(np.sum(resid([T, b, params["dp0_kPa"]]) ** 2)) for T, b in starts]
    T_start, beta_start = starts[int(np.argmin(sse))]
    fit = least_squares(resid, [T_start, beta_start, params["dp0_kPa"]], bounds=([0.005, 0.0, -60.0], [2.0, 10.0, 60.0]),
                        diff_step=1e-3, max_nfev=80)
    T, beta, dp0 = (float(v) for v in fit.x)
    after = dict(with_dynamics(params, T, beta), dp0_kPa=dp0)
    large = abs(T - T0) >= 0.2 * T0 or abs(beta - beta0) >= 0.3
    evidence = {"nominal_T_s": T0, "nominal_beta": beta0}
    return Finding("position_dynamics", sub.signal, {"T_s": T, "beta": beta}, after, evidence, large)


def gain_error(sub, params):
    """Ratio of the true to the nominal position gain k of eq 2.1, dp0 refitted, least squares."""
    after = sub.fit(params, ("gain_ratio", "dp0_kPa"), [params["gain_ratio"], params["dp0_kPa"]], [0.2, -60.0],
                    [5.0, 60.0])
    ratio = after["gain_ratio"] / sub.nominal["gain_ratio"]
    evidence = {"nominal_gain_ratio": sub.nominal["gain_ratio"]}
    return Finding("gain_error", sub.signal, {"ratio": ratio}, after, evidence, abs(ratio - 1.0) >= 0.03)


def parameter_drift(sub, params):
    """Linear drift of p0 (kPa) or of the gain k with a slow signal (t, T_amb, p_amb); best of all pairs."""
    d = sub.data
    best = None
    for signal in DRIFT_SIGNALS:
        if signal not in d or np.ptp(d[signal]) <= 1e-9:
            continue
        s = d[signal]
        center, span = float(np.mean(s)), float(np.ptp(s))
        for parameter, scale in (("p0", 10.0), ("k", 0.2)):
            def trial(x, parameter=parameter, signal=signal, center=center, span=span):
                """Model with a drift of x[0] over the signal's range and opening-pressure offset x[1] (kPa)."""
                drift = {"parameter": parameter, "signal": signal, "center": center, "slope": x[0] / span}
                return dict(params, drift=drift, dp0_kPa=x[1])

            fit = least_squares(lambda x: sub.residual(trial(x))[sub.train], [0.0, params["dp0_kPa"]],
                                x_scale=[scale, 2.0], diff_step=1e-3, max_nfev=40)
            fitted = trial(fit.x)
            sse = training_sse(sub, sub.predict(fitted))
            if best is None or sse < best[0]:
                best = (sse, parameter, signal, float(fit.x[0]), fitted)
    if best is None:
        return None
    _, parameter, signal, total, after = best
    large = abs(total) >= (1.0 if parameter == "p0" else 0.03)
    unit = "kPa" if parameter == "p0" else "ratio"
    parameters = {"parameter": parameter, "signal": signal, "change_over_record": total, "unit": unit}
    return Finding("parameter_drift", sub.signal, parameters, after, {"signal_range": float(np.ptp(d[signal]))}, large)
