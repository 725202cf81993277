"""Seeded hidden engines for the fit tests, recorded as a real ECU logs them.

``draw_engine`` draws an engine that differs from the shipped one (turbine power +-30 %, inertia x0.5..x2,
spring pressure +-15 kPa, compressor efficiency +-10 %, wastegate gain +-30 %). ``record`` runs it
closed loop on the shipped calibration ("pull": full throttle, a speed ramp, boost-reference steps) or
open loop ("steps": duty steps at held speeds with slow ramps between them) and keeps what an ECU log
holds: the ECU columns only, 5-20 Hz with jittered stamps, sensor noise on the logged boost, the ECU's
duty as it commanded it at the stamp.
"""

import math

import numpy as np

from ecuboost.calibration import load_calibration
from ecuboost.fit import parameters
from ecuboost.plant import load_plant_parameters
from ecuboost.sim.schedule import Schedule
from ecuboost.sim.simulate import simulate_closed_loop, simulate_open_loop

HIDDEN = {"turbine_power": ("scale", 0.7, 1.3), "inertia": ("scale", 0.5, 2.0),
          "spring_pressure": ("offset", -15.0, 15.0),
          "compressor_efficiency": ("scale", 0.9, 1.1), "wastegate_gain": ("scale", 0.7, 1.3)}
"""How the hidden engines differ: coordinate -> (kind, low, high) of the ratio or offset (kPa), drawn uniformly
(the inertia log-uniformly)."""
ECU_COLUMNS = ("t", "N", "wg_dc", "p_ic", "p_ref", "p_amb", "T_amb", "throttle")
LAB_COLUMNS = ECU_COLUMNS + ("wg_pos", "w_tc")
"""A test bench's log: the ECU columns, the wastegate position and the shaft speed."""
LAB_NOISE = {"wg_pos": 0.5, "w_tc": 100.0}
"""Noise (%, rad/s) on the lab signals."""
RATES_HZ = (5.0, 10.0, 12.5, 20.0)
ROW_HZ = 200.0
"""Rate (Hz) of the simulated rows the log's stamps are interpolated from."""


def draw_engine(rng):
    """{coordinate: z} of a hidden engine (ln ratio, or kPa)."""
    z = {}
    for name, (kind, lo, hi) in HIDDEN.items():
        if kind == "offset":
            z[name] = float(rng.uniform(lo, hi))
        else:
            z[name] = float(rng.uniform(math.log(lo), math.log(hi))) if name == "inertia" else \
                math.log(float(rng.uniform(lo, hi)))
    return z


def engine_parameters(z):
    """PlantParameters of the hidden engine {coordinate: z}."""
    base = load_plant_parameters()
    vector = np.array([z.get(name, 0.0) for name in parameters.NAMES])
    return base.with_overrides(parameters.overrides(base, vector), "hidden engine")


def ecu_log(cols, rng, fs_hz, noise_kPa, jitter=0.3, columns=ECU_COLUMNS):
    """The ``columns`` of simulated ``cols`` at jittered stamps around fs_hz (Hz), noise_kPa on the logged p_ic (and
    LAB_NOISE on the lab signals)."""
    t = cols["t"]
    n = int((t[-1] - t[0]) * fs_hz)
    stamps = t[0] + (np.arange(n) + 0.5 + rng.uniform(-jitter, jitter, n)) / fs_hz
    out = {}
    for name in columns:
        if name not in cols:
            continue
        column = cols[name]
        # a logger reads the latest value at its stamp (the duty the ECU holds), the rows at ROW_HZ are dense
        out[name] = stamps if name == "t" else column[np.searchsorted(t, stamps, side="right") - 1]
    out["p_ic"] = out["p_ic"] + noise_kPa * rng.standard_normal(n)
    for name, std in LAB_NOISE.items():
        if name in out:
            out[name] = out[name] + std * rng.standard_normal(n)
    return out


def pull_schedule(rng, duration_s):
    """Full-throttle schedule: speed ramp 2500..5500 rpm, boost reference steps every 2-4 s (kPa)."""
    N0 = float(rng.uniform(2300.0, 3000.0))
    N1 = min(5800.0, N0 + float(rng.uniform(150.0, 250.0)) * duration_s)
    knots, rows, t = [], [], 0.0
    while t < duration_s:
        N = N0 + (N1 - N0) * t / duration_s
        knots.append(t)
        rows.append([N, 100.0, np.nan, float(rng.uniform(140.0, 190.0))])
        t += float(rng.uniform(2.0, 4.0))
    knots.append(duration_s)
    rows.append([N1, 100.0, np.nan, rows[-1][3]])
    return Schedule(np.array(knots), np.array(rows), np.array([0.0] + [1.0] * (len(knots) - 1)))


def step_schedule(rng, duration_s, speeds_rpm=(2500.0, 4500.0)):
    """Open-loop schedule: duty steps every 1.5-3 s between 20 and 80 %, the speed starting in ``speeds_rpm`` and
    moving up to 400 rpm at each step (rpm)."""
    knots, rows, t, N = [], [], 0.0, float(rng.uniform(*speeds_rpm))
    while t < duration_s:
        knots.append(t)
        rows.append([N, 100.0, float(rng.uniform(20.0, 80.0)), np.nan])
        t += float(rng.uniform(1.5, 3.0))
        N = float(np.clip(N + rng.uniform(-400.0, 400.0), 2200.0, 5500.0))
    return Schedule(np.array(knots), np.array(rows), np.zeros(len(knots)))


def record(seed, kind="pull", duration_s=None, fs_hz=None, noise_kPa=None, engine=None, columns=ECU_COLUMNS,
           speeds_rpm=(2500.0, 4500.0)):
    """(log ``columns``, hidden engine {coordinate: z}, noise kPa) of one seeded record of ``kind`` (pull, steps; its
    speed starting in ``speeds_rpm``)."""
    rng = np.random.default_rng(seed)
    z = draw_engine(rng) if engine is None else engine
    duration_s = duration_s or float(rng.uniform(10.0, 30.0))
    fs_hz = fs_hz or float(rng.choice(RATES_HZ))
    noise_kPa = noise_kPa if noise_kPa is not None else float(rng.uniform(0.2, 0.5))
    plant = engine_parameters(z)
    span_s = duration_s + 1.0
    if kind == "pull":
        cal = load_calibration().updated({"feedforward_adaptation": {"enabled": False}}, "static map")
        cols = simulate_closed_loop(plant, cal, pull_schedule(rng, span_s), span_s, sample_rate_Hz=ROW_HZ, seed=-1)
    else:
        cols = simulate_open_loop(plant, step_schedule(rng, span_s, speeds_rpm), span_s, sample_rate_Hz=ROW_HZ,
                                  seed=-1)
    return ecu_log(cols, rng, fs_hz, noise_kPa, columns=columns), z, noise_kPa
