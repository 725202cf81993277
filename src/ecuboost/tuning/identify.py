"""Identify eq. 3.2's second-order model with dead time from one logged duty step (thesis 3.2.1).

The thesis' hand estimate (K, ζ from the overshoot, T from the peak) starts a least-squares fit with 95 %
intervals and NRMSE = RMS(residual) / |K·Δu|; unusable steps raise :class:`ExperimentRejected`.
"""

import math
from dataclasses import asdict, dataclass, field

import numpy as np
from scipy import stats
from scipy.optimize import least_squares
from scipy.signal import savgol_filter

from ecuboost.errors import ExperimentRejected
from ecuboost.tuning import model

PARAMETERS = ("K", "zeta", "T", "delay_s")


@dataclass(frozen=True)
class Limits:
    """Acceptance limits of a step (duty %, speed fraction, times s)."""

    min_step_pct: float = 1.0
    duty_hold_pct: float = 0.25
    active_region_pct: tuple = (0.0, 100.0)
    speed_tol_frac: float = 0.02
    min_pre_s: float = 0.5
    min_post_s: float = 1.0
    min_samples: int = 10
    settle_frac: float = 0.05
    min_snr: float = 3.0
    max_noise_frac: float = 0.1
    max_nrmse: float = 0.15


@dataclass(frozen=True)
class Identification:
    """An identified step: K (kPa/%), zeta, T (s), delay_s (s), 95 % intervals, NRMSE, thesis estimate."""

    K: float
    zeta: float
    T: float
    delay_s: float
    ci: dict
    nrmse: float
    y0_kPa: float
    u0_pct: float
    u1_pct: float
    t_step_s: float
    noise_kPa: float
    thesis: dict = field(default_factory=dict)
    accepted: bool = True
    reason: str = ""

    def to_dict(self):
        """JSON-ready dict with *_ci intervals."""
        d = asdict(self)
        for name, interval in d.pop("ci").items():
            d[f"{name}_ci"] = list(interval)
        return d

    def response(self, t_s):
        """Model output (kPa) at ``t_s`` (s)."""
        return self.y0_kPa + model.step_response(np.asarray(t_s) - self.t_step_s, self.K, self.zeta, self.T,
                                                 delay_s=self.delay_s, du=self.u1_pct - self.u0_pct)


def rejected_dict(reason):
    """to_dict's keys, null, for a rejected step."""
    d = {name: None for name in (*PARAMETERS, "nrmse", "y0_kPa", "u0_pct", "u1_pct", "t_step_s", "noise_kPa")}
    d.update({f"{name}_ci": None for name in PARAMETERS})
    d.update(thesis=None, accepted=False, reason=reason)
    return d


def _drift(t_s, y, level_kPa, what):
    """Reject ``y`` (kPa) drifting significantly by more than ``level_kPa``."""
    fit = stats.linregress(t_s, y)
    duration = t_s[-1] - t_s[0]
    drift = abs(fit.slope) * duration
    if drift > level_kPa and abs(fit.slope) > 3.0 * fit.stderr:
        raise ExperimentRejected(
            f"not settled {what}: p_ic drifts {drift:.3g} kPa over {duration:.3g} s "
            f"(allowed {level_kPa:.3g} kPa)")


def _split(t_s, u_pct, limits):
    """(index, pre duty %, post duty %) of the one duty step."""
    jumps = np.abs(np.diff(u_pct))
    i = int(np.argmax(jumps)) + 1
    u0, u1 = float(u_pct[i - 1]), float(u_pct[i])
    if abs(u1 - u0) < limits.min_step_pct:
        raise ExperimentRejected(f"no duty step: largest change {abs(u1 - u0):.3g} % < {limits.min_step_pct} %")
    for part, level, when in ((u_pct[:i], u0, "before"), (u_pct[i:], u1, "after")):
        spread = float(np.max(np.abs(part - level)))
        if spread > limits.duty_hold_pct:
            raise ExperimentRejected(
                f"duty not held {when} the step: varies by {spread:.3g} % (allowed {limits.duty_hold_pct} %)")
    pre_s, post_s = t_s[i - 1] - t_s[0], t_s[-1] - t_s[i]
    if i < limits.min_samples or pre_s < limits.min_pre_s:
        raise ExperimentRejected(f"too short before the step: {i} samples, {pre_s:.3g} s "
                                 f"(need {limits.min_samples} samples and {limits.min_pre_s} s)")
    if len(t_s) - i < limits.min_samples or post_s < limits.min_post_s:
        raise ExperimentRejected(f"too short after the step: {len(t_s) - i} samples, {post_s:.3g} s "
                                 f"(need {limits.min_samples} samples and {limits.min_post_s} s)")
    lo, hi = limits.active_region_pct
    for level in (u0, u1):
        if not lo < level < hi:
            raise ExperimentRejected(
                f"duty step {u0:.3g} -> {u1:.3g} % leaves the active region ({lo:.3g}, {hi:.3g}) %: saturating")
    return i, u0, u1


def thesis_estimate(t_s, y_kPa, *, t_step_s, y0_kPa, du_pct, noise_kPa):
    """Section 3.2.1 estimate {K kPa/%, zeta, T s} and the fit's start (T, delay s)."""
    post = t_s >= t_step_s
    tp, yp = t_s[post] - t_step_s, (y_kPa[post] - y0_kPa)
    tail = max(len(yp) // 4, 5)
    dy = float(np.mean(yp[-tail:]))
    window = max(2 * (len(yp) // 200) + 1, 5)
    rel = savgol_filter(yp, window, 2) / dy
    k_peak = int(np.argmax(rel))
    over = min(rel[k_peak] - 1.0, 0.95)
    t10 = float(tp[np.argmax(rel >= 0.1)])
    if over > max(0.01, 4.0 * noise_kPa / (abs(dy) * math.sqrt(window))):
        zeta = model.zeta_from_overshoot(over)
        t_peak = float(tp[k_peak])
        T = t_peak * math.sqrt(1.0 - zeta * zeta) / math.pi
        x_rise = model.peak_time(zeta, 1.0) - model.crossing_time(0.1, zeta, 1.0)
        T_from_rise = (t_peak - t10) / x_rise
    else:
        zeta = 1.0
        t90 = float(tp[np.argmax(rel >= 0.9)])
        T = T_from_rise = (t90 - t10) / (model.crossing_time(0.9, 1.0, 1.0) - model.crossing_time(0.1, 1.0, 1.0))
    delay = max(t10 - model.crossing_time(0.1, zeta, T_from_rise), 0.0)
    return {"K": dy / du_pct, "zeta": zeta, "T": T}, (T_from_rise, delay)


def _fit(t_s, y_kPa, *, t_step_s, du_pct, y0_kPa, guess, start):
    """Least squares of (baseline kPa, K, ζ, T s, delay s): values, 95 % intervals, residual."""
    T0, delay0 = start

    def residual(p):
        """Model minus measured p_ic (kPa)."""
        return p[0] + model.step_response(t_s - t_step_s, p[1], p[2], p[3], delay_s=p[4], du=du_pct) - y_kPa

    span = t_s[-1] - t_step_s
    x0 = np.array([y0_kPa, guess["K"], min(max(guess["zeta"], 0.05), 4.0), max(T0, 1e-3), min(delay0, span / 4)])
    lower = [-np.inf, -np.inf, 0.02, 1e-4, 0.0]
    upper = [np.inf, np.inf, 5.0, span, span / 2]
    x0 = np.clip(x0, np.add(lower, 1e-9), np.subtract(upper, 1e-9))
    sol = least_squares(residual, x0, bounds=(lower, upper), x_scale="jac", xtol=1e-12, ftol=1e-12)
    if not sol.success:
        raise ExperimentRejected(f"model fit did not converge: {sol.message}")
    dof = max(len(t_s) - len(x0), 1)
    s2 = 2.0 * sol.cost / dof
    cov = s2 * np.linalg.pinv(sol.jac.T @ sol.jac)
    half = stats.t.ppf(0.975, dof) * np.sqrt(np.maximum(np.diag(cov), 0.0))
    return sol.x, half, sol.fun


def identify_step(t_s, u_pct, y_kPa, N_rpm=None, limits=Limits()) -> Identification:
    """Identify K (kPa/%), ζ, T (s), dead time (s) from one duty step."""
    t_s, u_pct, y_kPa = (np.asarray(a, dtype=np.float64) for a in (t_s, u_pct, y_kPa))
    bad = ~(np.isfinite(u_pct) & np.isfinite(y_kPa))
    if bad.any():
        raise ExperimentRejected(f"non-finite wg_dc or p_ic at t = {t_s[np.argmax(bad)]:.6g} s")
    if t_s.size < 3:
        raise ExperimentRejected(f"{t_s.size} sample(s): a duty step needs samples before and after it")
    i, u0, u1 = _split(t_s, u_pct, limits)
    if N_rpm is not None:
        N_rpm = np.asarray(N_rpm, dtype=np.float64)
        spread, mean = float(np.ptp(N_rpm)), float(np.mean(N_rpm))
        if not np.isfinite(spread) or spread > limits.speed_tol_frac * mean:
            raise ExperimentRejected(f"engine speed not held: varies by {spread:.4g} rpm around {mean:.5g} rpm "
                                     f"(allowed {100 * limits.speed_tol_frac:.3g} %)")
    t_step, du = float(t_s[i]), u1 - u0
    pre_t, pre_y = t_s[:i], y_kPa[:i]
    y0 = float(np.mean(pre_y))
    trend = stats.linregress(pre_t, pre_y)
    noise = float(np.std(pre_y - (trend.intercept + trend.slope * pre_t), ddof=2))
    tail = slice(i + max((len(t_s) - i) * 3 // 4, 0), None)
    dy = float(np.mean(y_kPa[tail])) - y0
    if abs(dy) <= limits.min_snr * noise or dy == 0.0:
        raise ExperimentRejected(f"no response above noise: p_ic changes {dy:.3g} kPa, noise {noise:.3g} kPa "
                                 f"(step outside the active region?)")
    if noise > limits.max_noise_frac * abs(dy):
        raise ExperimentRejected(f"too noisy: noise {noise:.3g} kPa is {100 * noise / abs(dy):.3g} % of the "
                                 f"{abs(dy):.3g} kPa response (allowed {100 * limits.max_noise_frac:.3g} %)")
    _drift(pre_t, pre_y, limits.settle_frac * abs(dy), "before the step")
    _drift(t_s[tail], y_kPa[tail], limits.settle_frac * abs(dy), "after the step")
    guess, start = thesis_estimate(t_s, y_kPa, t_step_s=t_step, y0_kPa=y0, du_pct=du, noise_kPa=noise)
    values, half, res = _fit(t_s, y_kPa, t_step_s=t_step, du_pct=du, y0_kPa=y0, guess=guess, start=start)
    base, K, zeta, T, delay = (float(v) for v in values)
    needed = delay + model.settling_time(zeta, T)
    if t_s[-1] - t_step < needed:
        raise ExperimentRejected(f"too short after the step: {t_s[-1] - t_step:.3g} s recorded, the identified "
                                 f"model needs {needed:.3g} s to settle within 2 %")
    nrmse = float(np.sqrt(np.mean(res ** 2)) / abs(K * du))
    if nrmse > limits.max_nrmse:
        raise ExperimentRejected(f"model does not fit: NRMSE {nrmse:.3g} > {limits.max_nrmse}")
    ci = {name: (v - h, v + h) for name, v, h in zip(PARAMETERS, (K, zeta, T, delay), (float(x) for x in half[1:]))}
    return Identification(K=K, zeta=zeta, T=T, delay_s=delay, ci=ci, nrmse=nrmse, y0_kPa=base, u0_pct=u0,
                          u1_pct=u1, t_step_s=t_step, noise_kPa=noise, thesis=guess)


def identify_measured(data, limits=Limits()) -> Identification:
    """identify_step on MeasuredData (t s, wg_dc %, p_ic kPa, N rpm)."""
    try:
        return identify_step(data["t"], data["wg_dc"], data["p_ic"], data["N"] if "N" in data else None, limits)
    except ExperimentRejected as exc:
        raise ExperimentRejected(f"{data.source}: {exc}") from None
