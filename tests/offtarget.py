"""Closed-loop pulls whose ECU does not hold its target (for the tests): boost sits several kPa off p_ref.

The plant (ecuboost.plant, stepped from Python) runs under a small ECU written here, not the project's
controller: feedforward map (bilinear over N x p_ref, off by a hidden correction per speed row) plus a PI whose
integrator is one of
- ``limited``: bounded to +-I_MAX_PCT like the integrator limit of a Bosch ME7 (KFLDIMX),
- ``frozen``: frozen over part of the pull (held at its value, as an ECU does outside its integration window),
- ``weak``: a gain so small that it never catches up within the pull,
with a small P term, the duty capped (the cap the ECU holds during the spool). The log has only the columns an ECU
logs, at 5-20 Hz with jittered stamps. Replays exactly from its seed.
"""

import numpy as np
import synthetic

from ecuboost.plant import load_plant_parameters
from ecuboost.plant.stepper import Plant

KINDS = ("limited", "frozen", "weak")
"""How the generated ECU's integrator fails to hold the target."""
TICK_S = 0.01
"""The generated ECU's tick (s)."""
I_MAX_PCT = (0.5, 1.5)
"""Range of the integrator bound (% duty) of a ``limited`` ECU."""
MIN_COVER_S = 1.0
"""A speed row counts as covered when the pull spends this long (s) within a quarter cell of it off the spool."""
TOLERANCE_PCT = 1.5
"""A correction found within this (% duty) of the hidden one is recovered."""
START_S = 2.0
"""The pull's first seconds (s): boost rises to its target, nothing steady to learn from."""


def bilinear(cal, N_rpm, p_ref_kPa):
    """Feedforward duty (%) of ``cal`` at (N_rpm, p_ref_kPa), clamped bilinear interpolation."""
    duty = np.asarray(cal.ff_duty, float)
    by_row = np.array([np.interp(p_ref_kPa, cal.ff_p_ref, row) for row in duty])
    return float(np.interp(N_rpm, cal.ff_N, by_row))


def ecu_gains(rng, kind):
    """(Kp %/kPa, Ki %/(kPa s), integrator bound % duty, frozen share of the pull 0..1 and where it starts 0..1)."""
    kp = float(rng.uniform(0.1, 0.3))
    if kind == "limited":
        return kp, float(rng.uniform(0.5, 1.5)), float(rng.uniform(*I_MAX_PCT)), 0.0, 0.0
    if kind == "frozen":
        share = float(rng.uniform(0.5, 0.8))
        return kp, float(rng.uniform(0.3, 0.8)), np.inf, share, float(rng.uniform(0.0, 1.0 - share))
    return kp, float(rng.uniform(0.01, 0.04)), np.inf, 0.0, 0.0


def run_ecu(rng, params, cal, kind, N0, N1, p_ref, duration_s, cap_pct, noise_kPa):
    """Closed loop of the generated ECU on the plant over duration_s (s), ticked every TICK_S: columns at 100 Hz."""
    kp, ki, i_max, frozen_share, frozen_at = ecu_gains(rng, kind)
    plant = Plant(params, p_amb_kPa=101.3, T_amb_K=298.0)
    plant.advance(3.0, cal.u_lo, 100.0, N0)  # warm-up at the pull's first speed, wastegate open
    n = int(round(duration_s / TICK_S))
    cols = {k: np.empty(n) for k in ("t", "N", "wg_dc", "p_ic", "u_ff")}
    integral = 0.0
    y = plant.outputs()["p_ic"]
    for k in range(n):
        t = k * TICK_S
        N = N0 + (N1 - N0) * t / duration_s
        u_ff = bilinear(cal, N, p_ref)
        e = p_ref - (y + noise_kPa * rng.standard_normal())
        u = u_ff + kp * e + integral
        frozen = frozen_at <= t / duration_s < frozen_at + frozen_share
        if not frozen and cal.u_lo < u < cap_pct:  # conditional integration: held while the duty is saturated
            integral = float(np.clip(integral + ki * e * TICK_S, -i_max, i_max))
        duty = float(np.clip(u, cal.u_lo, cap_pct))
        y = plant.advance(TICK_S, duty, 100.0, N)
        for name, value in (("t", t), ("N", N), ("wg_dc", duty), ("p_ic", y), ("u_ff", u_ff)):
            cols[name][k] = value
    return cols


def covered_speeds(cols, cal, p_ref, cap_pct, tolerance_kPa=3.0):
    """Speed rows (rpm) the pull passes for MIN_COVER_S within a quarter cell, START_S after its start and 1 s after
    the spool (duty at its cap, boost tolerance_kPa below target)."""
    off_spool = ~((cols["wg_dc"] >= cap_pct - 0.5) & (cols["p_ic"] < p_ref - tolerance_kPa))
    spool_end = np.argmax(off_spool) if off_spool.any() else len(off_spool)
    after = np.arange(len(off_spool)) >= max(spool_end + int(1.0 / TICK_S), int(START_S / TICK_S))
    step = float(np.min(np.diff(cal.ff_N)))
    return [float(N) for N in cal.ff_N
            if np.sum(after & off_spool & (np.abs(cols["N"] - N) <= step / 4.0)) * TICK_S >= MIN_COVER_S]


def generate_offtarget(seed, kind=None, effects=None, n_effects=None, duration_s=None, fs_hz=None):
    """A full-throttle pull (8-15 s, 5-20 Hz) under an ECU that does not hold target, its map off by a hidden
    feedforward_error (3-8 % duty per speed row, drawn unless ``effects`` given; none if n_effects == 0).

    Returns (columns, hidden effects with 'covered_rpm', the calibration the ECU ran).
    """
    from oracles import ORACLES

    rng = np.random.default_rng(seed + 70_000)
    drawn = str(rng.choice(KINDS))  # drawn either way: a seed replays the same pull whatever kind is asked for
    kind = kind or drawn
    duration_s = duration_s or float(rng.uniform(8.0, 15.0))
    fs_hz = fs_hz or float(rng.choice(synthetic.PULL_RATES_HZ))
    params = load_plant_parameters()
    base = synthetic.static_calibration()
    p_ref = float(rng.choice([p for p in base.ff_p_ref if 150.0 <= p <= 180.0]))
    cal = synthetic.matched_column(params, base, p_ref)
    if effects is None:
        effects = {} if n_effects == 0 else {"feedforward_error": ORACLES["feedforward_error"].draw(
            rng, None, cal.ff_N, magnitude_pct=(3.0, 8.0), smooth=True)}
    if "feedforward_error" in effects:
        cal = synthetic.with_correction(cal, effects["feedforward_error"]["correction_pct"])
    N0 = float(rng.uniform(2800.0, 3400.0))
    N1 = min(5600.0, N0 + float(rng.uniform(150.0, 250.0)) * duration_s)
    cap = float(rng.uniform(80.0, 95.0))
    noise = float(rng.uniform(0.2, 0.5))
    span_s = duration_s + 1.0
    cols = run_ecu(rng, params, cal, kind, N0, N1, p_ref, span_s, cap, noise)
    cols.update(p_ref=np.full(cols["t"].size, p_ref), p_amb=np.full(cols["t"].size, 101.3),
                T_amb=np.full(cols["t"].size, 298.0), throttle=np.full(cols["t"].size, 100.0))
    cols["p_ic"] = cols["p_ic"] + rng.normal(0.0, float(rng.uniform(0.2, 0.5)), cols["t"].size)
    sampled = synthetic.jittered({name: cols[name] for name in synthetic.ECU_COLUMNS}, rng, fs_hz)
    if "feedforward_error" in effects:
        effects = {"feedforward_error": dict(effects["feedforward_error"], tolerance_pct=TOLERANCE_PCT,
                                             covered_rpm=covered_speeds(cols, cal, p_ref, cap))}
    return sampled, effects, cal
