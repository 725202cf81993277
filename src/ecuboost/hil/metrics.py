"""Bench metrics from a decoded run: the worst p_ref step response of p_ic, IAE over the run (kPa·s),
and bus timing figures.
"""

import math

import numpy as np

from ecuboost.metrics import step_metrics

STEP_MIN_KPA = 1.0
"""Smallest change of p_ref (kPa) counted as a reference step."""

METRIC_KEYS = ("overshoot_kPa", "rise_time_s", "settling_time_s", "iae_kPa_s", "steady_state_error_kPa",
               "deadline_misses", "latency_p50_ms", "latency_p99_ms", "frames_rejected")
"""Keys every metrics.json has (docs/hil.md); more keys may follow them."""


def _finite_or_none(value):
    """Return ``value`` as a float, or None if it is NaN / infinite (JSON has no NaN)."""
    return float(value) if value is not None and math.isfinite(value) else None


def reference_steps(t_s, p_ref_kPa):
    """Return [(t_step s, r0 kPa, r1 kPa, t_end s)] per change of p_ref over STEP_MIN_KPA."""
    t, r = np.asarray(t_s), np.asarray(p_ref_kPa)
    valid = np.isfinite(r)
    t, r = t[valid], r[valid]
    jumps = np.flatnonzero(np.abs(np.diff(r)) > STEP_MIN_KPA) + 1
    ends = list(t[jumps[1:]]) + [t[-1]] if jumps.size else []
    return [(float(t[j]), float(r[j - 1]), float(r[j]), float(end)) for j, end in zip(jumps, ends)]


def step_response_metrics(t_s, p_ref_kPa, p_ic_kPa) -> dict:
    """Return the step-response part of metrics.json (kPa, s) from t, p_ref and p_ic."""
    t, r, y = (np.asarray(a, dtype=np.float64) for a in (t_s, p_ref_kPa, p_ic_kPa))
    valid = np.isfinite(r) & np.isfinite(y)
    iae = float(np.trapezoid(np.abs(r[valid] - y[valid]), t[valid])) if valid.sum() > 1 else math.nan
    steps = []
    for t_step, r0, r1, t_end in reference_steps(t, r):
        inside = (t < t_end) & valid
        if np.count_nonzero(inside & (t >= t_step)) < 2:
            continue  # the run ended at the step (an interrupted run): nothing of the response to judge
        m = step_metrics(t[inside], y[inside], t_step, r0, r1, tail_s=min(1.0, 0.25 * (t_end - t_step)))
        steps.append({"t_s": t_step, "from_kPa": r0, "to_kPa": r1, **{k: _finite_or_none(v) if isinstance(
            v, float) else v for k, v in m.to_dict().items()}})

    def worst(key, magnitude=abs):
        """Largest ``key`` over the steps by ``magnitude``; None if a step never got there."""
        values = [s[key] for s in steps]
        if not values or any(v is None for v in values):
            return None
        return max(values, key=magnitude)

    return {
        "overshoot_kPa": worst("overshoot_kPa"),
        "rise_time_s": worst("rise_s"),
        "settling_time_s": worst("settling_s"),
        "iae_kPa_s": _finite_or_none(iae),
        "steady_state_error_kPa": worst("steady_error_kPa"),
        "steps": steps,
    }


UNITS = {"overshoot_kPa": "kPa", "rise_time_s": "s", "settling_time_s": "s", "iae_kPa_s": "kPa·s",
         "steady_state_error_kPa": "kPa", "deadline_misses": "", "latency_p50_ms": "ms", "latency_p99_ms": "ms",
         "frames_rejected": "", "jitter_p50_ms": "ms", "jitter_p99_ms": "ms", "failsafe_ticks": "",
         "frames_sent": "", "frames_logged": ""}


def metrics_table(metrics) -> str:
    """Return the headline metrics as an aligned two-column text table."""
    rows = [(key, metrics.get(key)) for key in UNITS]
    width = max(len(key) for key, _ in rows)
    lines = []
    for key, value in rows:
        if value is None:
            text = "n/a (a step did not settle in its band)" if key == "settling_time_s" else "n/a"
        else:
            text = f"{value:.4g} {UNITS[key]}" if isinstance(value, float) else f"{value} {UNITS[key]}"
        lines.append(f"  {key:<{width}}  {text}".rstrip())
    return "\n".join(lines)
