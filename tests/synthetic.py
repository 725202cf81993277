"""Seeded generators of "measured" data from a truth plant: the nominal model plus hidden effects (for the tests).

``generate``: the actuator submodels alone (fast), nominal plus one or two catalogue effects drawn at
random (kind; magnitude and model change from the effect's class), driven by random duty steps and ramps at random engine speeds, with sensor
noise and a random sample rate. ``generate_plant``: the whole plant simulation (ecuboost.plant) with the
effects set through its parameter-file knobs. Both replay exactly from their seed.
"""

import numpy as np
from scipy.integrate import cumulative_trapezoid
from scipy.signal import lfilter, lsim

from ecuboost.analysis import sensing, submodels
from ecuboost.analysis.effects import EFFECTS, load_catalogue
from ecuboost.analysis.model import nominal_model
from ecuboost.calibration import load_calibration
from ecuboost.plant import load_plant_parameters
from ecuboost.plant.conditions import Conditions
from ecuboost.sim.schedule import Schedule
from ecuboost.sim.simulate import simulate_closed_loop, simulate_open_loop
from oracles import ORACLES

load_catalogue()

ACTUATOR_EFFECTS = ("transport_delay", "position_dynamics", "pressure_map_shape", "actuator_hysteresis",
                    "gain_error", "aliased_pulsation", "parameter_drift")
"""Effects the actuator-level truth plant can hide (pulsation on p_wg)."""
PLANT_EFFECTS = ("transport_delay", "position_dynamics", "pressure_map_shape", "actuator_hysteresis",
                 "gain_error", "aliased_pulsation", "sensor_bias", "sensor_lag")
"""Effects the plant simulation can hide through its parameter-file knobs (pulsation on p_ic)."""
SAMPLE_RATES_HZ = (50.0, 80.0, 100.0, 200.0)


def truth_model(effects, cols, nominal):
    """The analysis model of the truth: ``nominal`` changed by each hidden effect {name: parameters}."""
    model = nominal
    for name, parameters in effects.items():
        model = EFFECTS[name].change(model, parameters, cols)
    return model


HIDING_PAIRS = ({"aliased_pulsation", "sensor_lag"},)
"""Pairs not drawn together: a lagged p_ic sensor filters the pulsation by 1/sqrt(1 + (2 pi f tau)^2), about
1/60 at 113 Hz and 0.09 s, so the pulsation would be hidden for good."""


def draw_truth(rng, n_effects, nominal, catalogue=ACTUATOR_EFFECTS):
    """Draw ``n_effects`` distinct effects of ``catalogue`` (no HIDING_PAIRS) with their parameters: {name: params}."""
    names = [str(n) for n in rng.choice(catalogue, size=n_effects, replace=False)]
    while set(names) in HIDING_PAIRS:
        names = [str(n) for n in rng.choice(catalogue, size=n_effects, replace=False)]
    return {name: ORACLES[name].draw(rng, nominal) for name in names}


def inputs(rng, duration_s, fs_hz, duty_pct=None):
    """Random operating points: engine speed segments (rpm), duty steps and ramps (%) unless ``duty_pct`` (one value
    per sample) is given, feeding pressures (kPa)."""
    n = int(round(duration_s * fs_hz))
    t = np.arange(n) / fs_hz
    N = np.empty(n)
    wg_dc = np.empty(n)
    i = 0
    while i < n:
        length = int(rng.uniform(8.0, 16.0) * fs_hz)
        N[i:i + length] = rng.uniform(2000.0, 5000.0)
        i += length
    i = 0
    level = rng.uniform(0.0, 100.0)
    while i < n:
        length = int(rng.uniform(0.8, 3.0) * fs_hz)
        target = rng.uniform(0.0, 100.0)
        if rng.random() < 0.25:
            wg_dc[i:i + length] = np.linspace(level, target, length)[: n - i]
        else:
            wg_dc[i:i + length] = target
        level = target
        i += length
    if duty_pct is not None:
        wg_dc = np.asarray(duty_pct, dtype=float)
    p_amb = np.full(n, rng.uniform(95.0, 102.0))
    T_amb = np.full(n, rng.uniform(280.0, 305.0))
    boost = np.interp(N, [2000.0, 3500.0, 5000.0], [70.0, 120.0, 130.0])
    share = 0.3 + 0.7 * np.clip((wg_dc - 5.0) / 90.0, 0.0, 1.0)
    tau = 0.4
    a = np.exp(-1.0 / (tau * fs_hz))
    target = boost * share
    lift = lfilter([1.0 - a], [1.0, -a], target, zi=[a * target[0]])[0]
    p_ac = p_amb + 8.0 + lift
    p_bc = p_amb - 0.02 * lift
    throttle = np.full(n, 100.0)
    return {"t": t, "N": N, "wg_dc": wg_dc, "p_amb": p_amb, "T_amb": T_amb, "throttle": throttle,
            "p_ac": p_ac, "p_bc": p_bc}


def generate(seed, effects=None, n_effects=None, duration_s=120.0, fs_hz=None, duty_pct=None, slow=None):
    """Measured-data columns and the hidden truth {name: params} for ``seed`` (effects drawn unless given; the duty
    drawn unless ``duty_pct`` gives it per sample).

    ``slow(t)``: extra recorded columns {name: series} (replacing the constant ones) the truth may depend on.
    """
    rng = np.random.default_rng(seed)
    nominal = nominal_model()
    fs_hz = fs_hz or float(rng.choice(SAMPLE_RATES_HZ))
    if effects is None:
        effects = draw_truth(rng, n_effects if n_effects is not None else int(rng.integers(1, 3)), nominal)
    cols = inputs(rng, duration_s, fs_hz, duty_pct)
    if slow is not None:
        cols.update(slow(cols["t"]))
    truth = truth_model(effects, cols, nominal)
    p_wg = submodels.actuator_pressure(truth, cols)
    pos = submodels.predict_position(truth, cols, p_wg, fs_hz)
    noise_p, noise_pos = rng.uniform(0.3, 1.0), rng.uniform(0.3, 1.0)
    cols["p_wg"] = sensing.measured(truth, "p_wg", cols, p_wg) + rng.normal(0.0, noise_p, p_wg.size)
    cols["wg_pos"] = pos + rng.normal(0.0, noise_pos, pos.size)
    cols["p_ac"] = cols["p_ac"] + rng.normal(0.0, 0.2, p_wg.size)
    cols["p_bc"] = cols["p_bc"] + rng.normal(0.0, 0.2, p_wg.size)
    return cols, effects


def with_length(generator, lo_s, hi_s):
    """``generator`` whose record length (s) is drawn per seed from lo_s..hi_s."""
    def draw(seed, n_effects=None):
        """One record of ``generator`` for ``seed`` with its own length."""
        return generator(seed, n_effects=n_effects, duration_s=float(np.random.default_rng(seed + 77).uniform(lo_s, hi_s)))

    draw.__name__ = generator.__name__
    return draw


SENSOR_SIGNALS = {"sensor_bias": ("p_wg", "wg_pos"), "sensor_lag": ("wg_pos",)}
"""Actuator signals ``generate_sensor`` hides each sensor effect on (a lag on p_wg would also reshape the position
path's input, which the position submodel takes as measured)."""


def generate_sensor(seed, n_effects=None, duration_s=60.0, fs_hz=None):
    """``generate`` with one sensor effect on an actuator signal (none if n_effects == 0), drawn from ``seed``."""
    if n_effects == 0:
        return generate(seed, effects={}, duration_s=duration_s, fs_hz=fs_hz)
    rng = np.random.default_rng(seed + 10_000)
    name = str(rng.choice(sorted(SENSOR_SIGNALS)))
    effect = dict(ORACLES[name].draw(rng, nominal_model()), sensor=str(rng.choice(SENSOR_SIGNALS[name])))
    return generate(seed, effects={name: effect}, duration_s=duration_s, fs_hz=fs_hz)


def plant_overrides(effects):
    """Plant parameter-file overrides ('section.key' -> value) that hide ``effects`` in the plant simulation."""
    out = {}
    for name, parameters in effects.items():
        out.update(ORACLES[name].plant_knobs(parameters))
    return out


def plant_schedule(rng, duration_s):
    """Random open-loop schedule: speed segments 2000-5000 rpm, full throttle, duty steps and ramps (%)."""
    knots, rows, ramps = [], [], []
    t, N, seg_end = 0.0, rng.uniform(2000.0, 5000.0), rng.uniform(8.0, 16.0)
    while t < duration_s:
        if t >= seg_end:
            N, seg_end = rng.uniform(2000.0, 5000.0), t + rng.uniform(8.0, 16.0)
        knots.append(t)
        rows.append([N, 100.0, rng.uniform(0.0, 100.0), np.nan])
        ramps.append(float(rng.random() < 0.2))
        t += rng.uniform(0.8, 3.0)
    ramps[0] = 0.0
    return Schedule(np.array(knots), np.array(rows), np.array(ramps))


def generate_plant(seed, effects=None, n_effects=None, duration_s=120.0, fs_hz=None):
    """Measured-data columns from the plant simulation with hidden ``effects`` (drawn unless given), and the truth."""
    rng = np.random.default_rng(seed)
    nominal = nominal_model()
    fs_hz = fs_hz or float(rng.choice(SAMPLE_RATES_HZ))
    if effects is None:
        n = n_effects if n_effects is not None else int(rng.integers(1, 3))
        effects = draw_truth(rng, n, nominal, PLANT_EFFECTS)
    params = load_plant_parameters().with_overrides(plant_overrides(effects), "hidden effects")
    noise = {"p_ic": rng.uniform(0.2, 0.6), "p_wg": rng.uniform(0.3, 1.0), "wg_pos": rng.uniform(0.3, 1.0),
             "p_ac": 0.2, "p_bc": 0.2}
    cols = simulate_open_loop(params, plant_schedule(rng, duration_s), duration_s, sample_rate_Hz=fs_hz,
                              conditions=Conditions(rng.uniform(95.0, 102.0), rng.uniform(280.0, 305.0)), noise=noise,
                              seed=int(rng.integers(0, 2**31 - 1)))
    keep = ("t", "N", "throttle", "wg_dc", "p_amb", "T_amb", "p_ic", "p_ac", "p_bc", "p_wg", "wg_pos", "m_air")
    return {name: cols[name] for name in keep}, effects


CLOSED_LOOP_SPEEDS_RPM = (2500.0, 3500.0, 4500.0)
"""Speeds (rpm, rows of the default feedforward map) of closed-loop data."""
MARGIN_KPA = 4.0
"""A reference is used only if the plant reaches it with this margin (kPa) inside the duty range 2..98 %."""


def steady_boost(params, N_rpm, duty_pct, settle_s=8.0):
    """Steady p_ic (kPa) of the plant held at full throttle, speed N_rpm and duty duty_pct (%)."""
    cols = simulate_open_loop(params, Schedule.constant(N_rpm, 100.0, duty_pct), settle_s, sample_rate_Hz=20.0)
    return float(np.mean(cols["p_ic"][-20:]))


def reachable_references(params, calibration):
    """Feedforward-map columns p_ref (kPa) the plant holds at each CLOSED_LOOP_SPEEDS_RPM with duty inside 2..98 %."""
    out = {}
    for N in CLOSED_LOOP_SPEEDS_RPM:
        low, high = steady_boost(params, N, 2.0), steady_boost(params, N, 98.0)
        out[N] = tuple(p for p in calibration.ff_p_ref if low + MARGIN_KPA < p < high - MARGIN_KPA)
    return out


def matched_calibration(params, calibration, references):
    """``calibration`` with the feedforward duty (%) at the ``references`` {N: p_refs} found by bisection on the plant."""
    duty = [list(row) for row in calibration.ff_duty]
    for i, N in enumerate(calibration.ff_N):
        for j, p_ref in enumerate(calibration.ff_p_ref):
            if p_ref not in references.get(N, ()):
                continue
            lo, hi = 0.0, 100.0
            for _ in range(14):
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if steady_boost(params, N, mid) < p_ref else (lo, mid)
            duty[i][j] = 0.5 * (lo + hi)
    return calibration.updated({"feedforward": {"duty": duty}}, "matched to the plant")


def with_correction(cal, corrections, source="hidden feedforward error"):
    """``cal`` whose feedforward rows {N rpm: correction %} are off by minus the correction (clamped to 0..100 %)."""
    duty = [[min(max(v - corrections.get(float(N), 0.0), 0.0), 100.0) for v in row]
            for N, row in zip(cal.ff_N, cal.ff_duty)]
    return cal.updated({"feedforward": {"duty": duty}}, source)


def static_calibration():
    """The shipped calibration with a static map (adaptation off), as the hidden feedforward errors assume: an
    adapting ECU would learn the error away."""
    return load_calibration().updated({"feedforward_adaptation": {"enabled": False}}, "static map")


def generate_closed_loop(seed, effects=None, duration_s=180.0, fs_hz=None):
    """Closed-loop data (plant + controller) at the speeds with reachable references, the calibration the ECU ran.

    The feedforward map is matched to the plant, or off by a hidden correction per speed row.
    """
    rng = np.random.default_rng(seed)
    fs_hz = fs_hz or float(rng.choice(SAMPLE_RATES_HZ))
    params = load_plant_parameters()
    references = reachable_references(params, static_calibration())
    cal = matched_calibration(params, static_calibration(), references)
    used = [N for N in CLOSED_LOOP_SPEEDS_RPM if references[N]]
    effects = {} if effects is None else effects
    if "feedforward_error" in effects:
        corrections = effects["feedforward_error"]["correction_pct"]
        cal = with_correction(cal, corrections)
        effects = {"feedforward_error": {"correction_pct": {N: corrections[N] for N in used}}}
    knots, rows = [], []
    t = 0.0
    speeds = []
    while t < duration_s:
        if not speeds:
            speeds = [float(N) for N in rng.permutation(used)]
        N = speeds.pop()
        for _ in range(3):
            knots.append(t)
            rows.append([N, 100.0, np.nan, float(rng.choice(references[N]))])
            t += rng.uniform(10.0, 15.0)
    schedule = Schedule(np.array(knots), np.array(rows), np.zeros(len(knots)))
    noise = {"p_ic": rng.uniform(0.2, 0.5), "p_wg": 0.5, "wg_pos": 0.5, "p_ac": 0.2, "p_bc": 0.2}
    cols = simulate_closed_loop(params, cal, schedule, duration_s, sample_rate_Hz=fs_hz, noise=noise,
                                seed=int(rng.integers(0, 2**31 - 1)))
    keep = ("t", "N", "throttle", "wg_dc", "p_amb", "T_amb", "p_ic", "p_ref", "p_ac", "p_bc", "p_wg", "wg_pos",
            "u_ff", "P", "I", "D")
    if "feedforward_error" in effects:
        effects["feedforward_error"]["covered_rpm"] = on_target_speeds(cols, used)
    return {name: cols[name] for name in keep}, effects, cal


def on_target_speeds(cols, speeds, seconds=2.0, tolerance_kPa=2.0, within_rpm=250.0):
    """The ``speeds`` (rpm) near which (within_rpm) the record holds boost within tolerance_kPa of p_ref for ``seconds``."""
    on = np.abs(cols["p_ref"] - cols["p_ic"]) <= tolerance_kPa
    dt = float(np.median(np.diff(cols["t"])))
    return [N for N in speeds if np.sum(on & (np.abs(cols["N"] - N) <= within_rpm)) * dt >= seconds]


ECU_COLUMNS = ("t", "N", "wg_dc", "p_ic", "p_ref", "p_amb", "T_amb", "throttle", "u_ff")
"""The columns a real ECU log has."""
PULL_RATES_HZ = (5.0, 10.0, 12.5, 20.0)
"""Sample rates of the pulls (before jitter)."""


def jittered(cols, rng, fs_hz, jitter=0.3):
    """``cols`` sampled at fs_hz (Hz) with timestamps jittered by up to ``jitter`` of a step, linearly interpolated."""
    t = cols["t"]
    n = int((t[-1] - t[0]) * fs_hz)
    times = t[0] + (np.arange(n) + 0.5 + rng.uniform(-jitter, jitter, n)) / fs_hz
    return {name: times if name == "t" else np.interp(times, t, col) for name, col in cols.items()}


def matched_column(params, calibration, p_ref_kPa):
    """``calibration`` with the feedforward column at p_ref_kPa matched to the plant at every speed row it reaches."""
    return matched_calibration(params, calibration, {float(N): (p_ref_kPa,) for N in calibration.ff_N})


def generate_pull(seed, effects=None, duration_s=None, fs_hz=None, columns=ECU_COLUMNS, noise_kPa=None):
    """A full-throttle closed-loop pull: speed ramp, one p_ref column, sparse jittered samples of ``columns``.

    Returns (columns, hidden effects, the calibration the ECU ran). Duration 5-15 s and rate 5-20 Hz are
    drawn unless given; boost below target at the start is a spool phase with the duty at its limit. A
    feedforward_error is hidden in the calibration's map, any other effect in the plant (its knobs). The p_ic noise
    (kPa, what the ECU reads and, drawn separately, what the log holds) is drawn unless given.
    """
    rng = np.random.default_rng(seed)
    duration_s = duration_s or float(rng.uniform(5.0, 15.0))
    fs_hz = fs_hz or float(rng.choice(PULL_RATES_HZ))
    effects = {} if effects is None else effects
    in_plant = {name: parameters for name, parameters in effects.items() if name != "feedforward_error"}
    params = load_plant_parameters().with_overrides(plant_overrides(in_plant), "hidden effects")
    base = static_calibration()
    p_ref = float(rng.choice([p for p in base.ff_p_ref if 150.0 <= p <= 180.0]))
    cal = matched_column(params, base, p_ref)
    if "feedforward_error" in effects:
        cal = with_correction(cal, effects["feedforward_error"]["correction_pct"])
    N0 = float(rng.uniform(2800.0, 3600.0))
    N1 = min(5500.0, N0 + float(rng.uniform(250.0, 200.0 * duration_s)))
    span_s = duration_s + 1.0  # the sparse samples then cover duration_s
    schedule = Schedule(np.array([0.0, span_s]), np.array([[N0, 100.0, np.nan, p_ref], [N1, 100.0, np.nan, p_ref]]),
                        np.array([0.0, 1.0]))
    noise = {"p_ic": rng.uniform(0.2, 0.5)}
    if noise_kPa is not None:
        noise["p_ic"] = noise_kPa
    noise_seed = int(rng.integers(0, 2**31 - 1))
    cols = simulate_closed_loop(params, cal, schedule, span_s, sample_rate_Hz=100.0, noise=noise, seed=noise_seed)
    sampled = jittered({name: cols[name] for name in columns}, rng, fs_hz)
    if "feedforward_error" in effects:
        hidden = effects["feedforward_error"]["correction_pct"]
        effects = dict(effects, feedforward_error={
            "correction_pct": hidden, "covered_rpm": on_target_speeds(cols, [float(N) for N in cal.ff_N])})
    return sampled, effects, cal


SLOW_RANGES = {"T_amb": (280.0, 315.0), "p_amb": (85.0, 102.0), "m_air": (0.03, 0.15), "w_tc": (8000.0, 15000.0),
               "p_im": (100.0, 200.0)}
"""Range (schema units) of each slowly varying signal ``generate_drift`` records: a parameter may follow any."""
MAX_SLOW_CORRELATION = 0.8
"""Slow profiles are redrawn until no two of them (nor one and time) correlate more than this: each is identifiable."""


def slow_profiles(rng, t_s, names):
    """Smooth random profiles {name: series} over t_s (s): three cosines of periods 1/3-2 record lengths, in SLOW_RANGES."""
    span = float(t_s[-1] - t_s[0])
    while True:
        out = {}
        for name in names:
            periods = rng.uniform(span / 3.0, 2.0 * span, 3)
            x = sum(rng.uniform(0.3, 1.0) * np.cos(2 * np.pi * t_s / p + rng.uniform(0, 2 * np.pi)) for p in periods)
            lo, hi = SLOW_RANGES[name]
            width = rng.uniform(0.4, 1.0) * (hi - lo)
            start = lo + rng.uniform(0.0, hi - lo - width)
            out[name] = start + width * (x - x.min()) / np.ptp(x)
        series = [t_s] + list(out.values())
        corr = np.abs(np.corrcoef(series)) - np.eye(len(series))
        if corr.max() <= MAX_SLOW_CORRELATION:
            return out


def generate_drift(seed, n_effects=None, duration_s=None, fs_hz=None):
    """``generate`` with slow T_amb, p_amb, m_air, w_tc, p_im columns and a parameter drifting with one slow signal
    or time (none if n_effects == 0); 40-90 s unless given."""
    rng = np.random.default_rng(seed + 20_000)
    duration_s = duration_s or float(rng.uniform(40.0, 90.0))
    signals = ("t",) + tuple(SLOW_RANGES)
    effects = {} if n_effects == 0 else {"parameter_drift": ORACLES["parameter_drift"].draw(rng, nominal_model(),
                                                                                          signals)}
    return generate(seed, effects=effects, duration_s=duration_s, fs_hz=fs_hz,
                    slow=lambda t: slow_profiles(rng, t, SLOW_RANGES))


SIGNAL_EFFECTS = {"sensor_bias": ("p_ic", "p_im", "p_wg", "wg_pos"), "sensor_lag": ("p_ic", "p_im", "p_wg", "wg_pos"),
                  "aliased_pulsation": ("p_ic", "p_im", "p_wg", "wg_pos"), "gain_error": ("p_ic", "p_im")}
"""Effects ``generate_signals`` hides on the measured signals of a plant simulation, and the signals each goes on."""
FEED_EFFECTS = {"sensor_bias": submodels.FEEDS, "sensor_lag": ("p_ac",), "aliased_pulsation": submodels.FEEDS}
"""Sensor effects ``generate_feeds`` hides on the logged feeding pressures (p_ac, p_bc) of the solenoid. Not a lag
on p_bc: before the compressor the pressure moves 2-3 kPa in these records, slowly, so a 0.05-0.3 s lag changes it
by less than its 0.2 kPa noise."""
SPARSE_SIGNAL_EFFECTS = {"sensor_bias": ("p_ic", "p_im", "wg_pos")}
"""The ones identifiable in a short record sampled at 10-20 Hz with jittered stamps: a lag under a sample step is not
resolved, the phase of an aliased pulsation is lost when the stamps jitter, and in 5-15 s a bias of p_wg trades with
the map's u_max and a boost gain with a bias."""
SPARSE_RATES_HZ = (10.0, 12.5, 20.0)
"""Rates of the short sparse records (at 5 Hz the simulated boost of a 5-15 s record is off by up to 8 kPa)."""
SIGNAL_NOISE = {"p_ic": (0.2, 0.6), "p_im": (0.2, 0.6), "p_wg": (0.3, 1.0), "wg_pos": (0.3, 1.0)}
"""Range of the noise standard deviation (signal units) of each measured signal."""


def sensed(name, parameters, cols, x):
    """The series x of a signal as read through the hidden effect ``name`` (bias, gain about p_amb, lag, pulsation)."""
    if name == "sensor_bias":
        return x + parameters["bias"]
    if name == "gain_error":
        return cols["p_amb"] + parameters["gain_ratio"] * (x - cols["p_amb"])
    if name == "sensor_lag":
        tau = parameters["lag_s"]
        _, y, _ = lsim(([[-1.0 / tau]], [[1.0 / tau]], [[1.0]], [[0.0]]), x, cols["t"], X0=[x[0]])
        return y
    phase = 2.0 * np.pi * cumulative_trapezoid(cols["N"] / 30.0, cols["t"], initial=0.0)
    return x + parameters["amplitude"] * np.sin(phase + parameters["phase"])


def generate_signals(seed, n_effects=None, duration_s=None, fs_hz=None, sparse=False, effects=None):
    """Plant-simulation record (with p_im) and one sensor or boost-gain effect on one measured signal, applied here.

    Drawn unless ``effects`` {name: parameters with 'sensor'} are given; none if n_effects == 0. Long: 40-90 s at
    50-200 Hz; ``sparse``: 5-15 s sampled at 10-20 Hz with jittered stamps (SPARSE_SIGNAL_EFFECTS only).
    Returns (columns, {name: parameters with 'sensor'}).
    """
    rng = np.random.default_rng(seed + 30_000)
    catalogue = SPARSE_SIGNAL_EFFECTS if sparse else SIGNAL_EFFECTS
    duration_s = duration_s or float(rng.uniform(5.0, 15.0) if sparse else rng.uniform(40.0, 90.0))
    fs_hz = fs_hz or float(rng.choice(SPARSE_RATES_HZ if sparse else SAMPLE_RATES_HZ))
    if effects is None and n_effects == 0:
        effects = {}
    if effects is None:
        name = str(rng.choice(sorted(catalogue)))
        signal = str(rng.choice(catalogue[name]))
        effect = ORACLES[name]
        parameters = effect.draw(rng, nominal_model(), signal) if name == "gain_error" else effect.draw(rng, None)
        effects = {name: dict(parameters, sensor=signal)}
    noise = {s: float(rng.uniform(*r)) for s, r in SIGNAL_NOISE.items()}
    span_s = duration_s + (1.0 if sparse else 0.0)
    cols = simulate_open_loop(load_plant_parameters(), plant_schedule(rng, span_s), span_s,
                              sample_rate_Hz=100.0 if sparse else fs_hz,
                              conditions=Conditions(rng.uniform(95.0, 102.0), rng.uniform(280.0, 305.0)),
                              noise={"p_ac": 0.2, "p_bc": 0.2}, seed=int(rng.integers(0, 2**31 - 1)))
    for name, parameters in effects.items():
        cols[parameters["sensor"]] = sensed(name, parameters, cols, cols[parameters["sensor"]])
    for signal, std in noise.items():
        cols[signal] = cols[signal] + rng.normal(0.0, std, cols[signal].size)
    keep = ("t", "N", "throttle", "wg_dc", "p_amb", "T_amb", "p_ic", "p_im", "p_ac", "p_bc", "p_wg", "wg_pos")
    cols = {name: cols[name] for name in keep}
    return (jittered(cols, rng, fs_hz) if sparse else cols), effects


def generate_feeds(seed, n_effects=None, duration_s=None, fs_hz=None):
    """``generate_signals`` with one FEED_EFFECTS effect on p_ac or p_bc (none if n_effects == 0), drawn from ``seed``."""
    rng = np.random.default_rng(seed + 50_000)
    effects = {}
    if n_effects != 0:
        name = str(rng.choice(sorted(FEED_EFFECTS)))
        effects = {name: dict(ORACLES[name].draw(rng, None), sensor=str(rng.choice(FEED_EFFECTS[name])))}
    return generate_signals(seed, duration_s=duration_s, fs_hz=fs_hz, effects=effects)


def generate_dynamics(seed, n_effects=None, duration_s=None, fs_hz=None):
    """``generate`` with asymmetric (opening/closing) or two-mode position dynamics hidden (none if n_effects == 0);
    40-90 s unless given."""
    rng = np.random.default_rng(seed + 40_000)
    duration_s = duration_s or float(rng.uniform(40.0, 90.0))
    kind = str(rng.choice(("asymmetric", "slow_mode")))
    effects = {} if n_effects == 0 else {"position_dynamics": ORACLES["position_dynamics"].draw(rng, nominal_model(),
                                                                                              kind)}
    return generate(seed, effects=effects, duration_s=duration_s, fs_hz=fs_hz)


RISING_LAG_S = 0.05
"""Time constant (s) of the actuator pressure of ``generate_rising``."""


def generate_rising(seed, n_effects=None, duration_s=60.0, fs_hz=None):
    """``generate`` whose actuator pressure rises with the duty (a valve of the other sense, which the nominal map,
    falling with the duty, cannot describe), computed here: p_bc + (p_ac - p_bc) clip((u - 10)/85, 0, 1)^1.5 of the duty u delayed by
    the nominal 0.1 s or a hidden transport_delay (none if n_effects == 0), lagged FALLING_LAG_S (scipy lsim); the
    position from it through the nominal position path."""
    rng = np.random.default_rng(seed + 50_000)
    nominal = nominal_model()
    effects = {} if n_effects == 0 else {"transport_delay": ORACLES["transport_delay"].draw(rng, nominal)}
    cols, _ = generate(seed, effects={}, duration_s=duration_s, fs_hz=fs_hz)
    t = cols["t"]
    u = np.interp(t - effects.get("transport_delay", {"delay_s": nominal.delay_s})["delay_s"], t, cols["wg_dc"])
    p = cols["p_bc"] + (cols["p_ac"] - cols["p_bc"]) * np.clip((u - 10.0) / 85.0, 0.0, 1.0) ** 1.5
    tau = RISING_LAG_S
    _, p, _ = lsim(([[-1.0 / tau]], [[1.0 / tau]], [[1.0]], [[0.0]]), p, t, X0=[p[0]])
    fs = 1.0 / float(t[1] - t[0])
    cols["p_wg"] = p + rng.normal(0.0, rng.uniform(0.3, 1.0), t.size)
    cols["wg_pos"] = submodels.predict_position(nominal, cols, p, fs) + rng.normal(0.0, rng.uniform(0.3, 1.0), t.size)
    return cols, effects
