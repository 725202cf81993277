"""Run each actuator submodel on the data's own inputs and fit its free parameters on the training samples.

Pressure submodel: inputs wg_dc (%), p_ac, p_bc (kPa) -> p_wg (kPa); free parameter u_max (%).
Position submodel: inputs p_wg (kPa), N (rpm) -> wg_pos (%); free parameter dp0_kPa (opening-pressure
offset). Boost submodel: inputs wg_dc (%), N (rpm), throttle (%), p_amb (kPa), T_amb (K) -> p_ic (kPa),
the plant simulated open loop with the (extended) actuator model, then the p_ic sensor terms.
Feedforward check (closed-loop data): the feedback share wg_dc - u_ff (% duty) at steady state.
Every other parameter keeps its nominal value unless a supported effect changes it.
"""

import threading
from concurrent.futures import Future
from dataclasses import dataclass, replace

import numpy as np

from ecuboost.analysis import series
from ecuboost.analysis.feedforward import FeedforwardModel
from ecuboost.analysis.noise import moving_samples, series_noise
from ecuboost.analysis.memo import Memo, table_key
from ecuboost.analysis.model import actuator_overrides
from ecuboost.analysis.replay import plant_on_record
from ecuboost.analysis.submodel import Submodel
from ecuboost.numeric import SHAPES
from ecuboost.numeric.sensors import pulsation_frequency_Hz
from ecuboost.plant import load_plant_parameters

DERIVED = ("u_fb",)
"""Columns build() derives from others; a missing one is reported through its sources."""
PLANT_OUTPUTS = ("p_ic", "p_im", "m_air", "w_tc", "p_ac", "p_bc")
"""Measured signals the plant simulation predicts from the logged inputs."""
RESOLUTION_S = 60.0
"""Seconds of the first record over which the input resolution of a plant output is measured."""
NOISE_SIMULATIONS = 8
NOISE_SPACING_S = 2.0
NOISE_IMPULSES = 200
NOISE_BUDGET_S = 600.0
"""The duty noise's share of a plant output's error: simulations, each with the noise put back at every
NOISE_SPACING_S (s), interleaved (the plant's answer to one sample of duty has all but died out by then); as many
as put it back on NOISE_IMPULSES samples, at most NOISE_SIMULATIONS and NOISE_BUDGET_S (s) of simulated time, at
least one: a short pull takes eight, an hour one."""
MIN_DUTY_NOISE_PCT = 0.05
"""Logged duty noise (% duty) below which its share is not simulated: half the step of a duty logged to 0.1 %."""
GAIN_REFERENCES = ("p_ic", "p_im")
"""Boost pressures whose gain error scales the rise above ambient pressure p_amb."""
FEEDS = ("p_ac", "p_bc")
"""Pressures before and after the compressor (kPa): they feed the solenoid, and the plant predicts them."""
ESTIMATED_FEEDS = (("p_ac", "p_ic", 5.0, "p_ic + 5 kPa (the intercooler's pressure drop, thesis 2.4)"),
                   ("p_bc", "p_amb", -1.0, "p_amb - 1 kPa (the air filter's pressure drop)"))
"""(feeding pressure, the column it is estimated from, offset kPa, how) when the record lacks it."""
FREE_SUPPLY = ("the plant model's p_ac on the record's inputs, its rise above p_amb times a factor fitted on the "
               "duty -> position path (supply_scale, a free parameter)")
SUPPLY_SCALE_RANGE = (0.2, 5.0)
"""Bounds of the free factor on the simulated supply pressure's rise."""


def pulsation_phase(t_s, N_rpm):
    """Exhaust-valve phase (rad) integrated (trapezoids) from N/30 Hz (4 cylinders, four-stroke, section 2.2.1)."""
    f = pulsation_frequency_Hz(N_rpm)
    steps = 0.5 * (f[1:] + f[:-1]) * np.diff(t_s)
    return 2.0 * np.pi * np.concatenate(([0.0], np.cumsum(steps)))


def sensor_lag(t_s, x, tau_s):
    """First-order lag 1/(tau s + 1) (tau_s in s) of the sampled signal x, FOH-discretised, at rest on x[0]."""
    if tau_s <= 0.0:
        return x
    return series.first_order_lag(x, float(t_s[1] - t_s[0]), float(tau_s))


def centred_mean(x, window):
    """Mean of x over ``window`` samples centred on each sample (near the ends the whole window, shifted inside), from
    cumulative sums."""
    sums = np.concatenate(([0.0], np.cumsum(x)))
    lo = np.maximum(np.arange(x.size) - window // 2, 0)
    hi = np.minimum(lo + window, x.size)
    lo = np.maximum(hi - window, 0)
    return (sums[hi] - sums[lo]) / (hi - lo)


def steady_segments(N_rpm, tol_rpm=20.0):
    """Segment number of every sample: a new segment starts where speed jumps by more than tol_rpm (rpm)."""
    return np.concatenate(([0], np.cumsum(np.abs(np.diff(N_rpm)) > tol_rpm)))


def pulsation_term(cols, ab):
    """Pulsation a*sin(phase) + b*cos(phase) (signal units), a and b per sample (or None: no pulsation)."""
    if ab is None:
        return 0.0
    a, b = ab
    sin, cos = crank_sin_cos(cols["t"], cols["N"])
    return a * sin + b * cos


_CRANK = []
"""(t, N, sin, cos) of the latest record: every pulsation on it shares them (its arrays are held, so ``is`` holds)."""


def crank_sin_cos(t_s, N_rpm):
    """sin and cos of the exhaust-valve phase over t_s (s) at N_rpm (rpm), kept for the latest pair of arrays."""
    if not (_CRANK and _CRANK[0] is t_s and _CRANK[1] is N_rpm):
        phase = pulsation_phase(t_s, N_rpm)
        _CRANK[:] = (t_s, N_rpm, np.sin(phase), np.cos(phase))
    return _CRANK[2], _CRANK[3]


def gain_reference(signal, cols):
    """What the gain of ``signal`` scales the rise above: ambient pressure p_amb (kPa) for a boost pressure, else 0."""
    return cols["p_amb"] if signal in GAIN_REFERENCES else 0.0


def measured(model, signal, cols, x):
    """What the sensor of ``signal`` reads for the true series x: gain about its reference, bias, first-order lag,
    then pulsation."""
    sensor = model.sensor(signal)
    if sensor.gain != 1.0:
        ref = gain_reference(signal, cols)
        x = ref + sensor.gain * (x - ref)
    out = sensor_lag(cols["t"], x + sensor.bias if sensor.bias != 0.0 else x, sensor.lag_s)
    return out if sensor.pulsation is None else out + pulsation_term(cols, sensor.pulsation)


def unmeasured(model, signal, cols):
    """The measured ``signal`` with its sensor's pulsation, bias and gain taken off (the lag is not inverted)."""
    return unsensed(model.sensor(signal), signal, cols)


FEEDING_PRESSURES = Memo(4)
"""The latest feeding pressures with their sensor terms taken off."""


SUPPLIES = Memo(4)
"""The latest supply pressure series (the simulated p_ac scaled by model.supply_scale)."""


def feeding_pressure(model, signal, cols):
    """The logged feeding pressure ``signal`` (p_ac or p_bc, kPa) with the sensor terms its own path found taken off,
    the lag too (x = y + lag * dy/dt, the slope of a cubic fitted over one lag); p_ac with its rise above p_amb
    scaled where the model has a supply_scale."""
    if signal == "p_ac" and model.supply_scale is not None:
        scale = float(model.supply_scale)
        return SUPPLIES.get(lambda: cols["p_amb"] + scale * (cols["p_ac"] - cols["p_amb"]), (cols["p_ac"], cols["p_amb"]),
                            scale)
    sensor = model.feeds.get(signal)
    if sensor is None:
        return cols[signal]

    def evaluate():
        """The logged series less the sensor's terms."""
        x = unsensed(sensor, signal, cols)
        if sensor.lag_s > 0.0 and x.size >= 5:
            from scipy.signal import savgol_filter  # imported here: scipy.signal takes long to load

            dt_s = float(cols["t"][1] - cols["t"][0])
            window = min(2 * max(2, int(round(sensor.lag_s / dt_s / 2.0))) + 1, x.size - (x.size % 2 == 0))
            x = x + sensor.lag_s * savgol_filter(x, window, 3, deriv=1, delta=dt_s, mode="interp")
        return x

    crank = () if sensor.pulsation is None else (cols["N"],)
    return FEEDING_PRESSURES.get(evaluate, (cols[signal], cols["t"], sensor) + crank, signal)


def unsensed(sensor, signal, cols):
    """The measured ``signal`` with the pulsation, bias and gain of ``sensor`` taken off (the lag is not inverted)."""
    x = cols[signal]
    if sensor.pulsation is not None:
        x = x - pulsation_term(cols, sensor.pulsation)
    if sensor.bias != 0.0:
        x = x - sensor.bias
    if sensor.gain != 1.0:
        ref = gain_reference(signal, cols)
        x = ref + (x - ref) / sensor.gain
    return x


MAP_PRESSURES = Memo(8)
DELAYED_PRESSURES = Memo(8)
"""The latest map pressures (per duty, feeding pressures, hysteresis and map) and their delayed series: a search
over the delay or a sensor term reuses them."""


def map_pressure(model, cols):
    """Actuator pressure p_wg (kPa) of ``model`` before the transport delay, for the duty and feeding pressures in
    ``cols``."""
    def evaluate():
        """The series through the play and the map."""
        u = cols["wg_dc"]
        if model.hysteresis_pct > 0.0:
            u = series.play(u, model.hysteresis_pct, model.play_start)
        return series.pressure_series(SHAPES[model.shape], u, p_ac, p_bc, model.u_min, model.u_max, model.alpha,
                                      model.plateau_pct)

    p_ac, p_bc = feeding_pressure(model, "p_ac", cols), feeding_pressure(model, "p_bc", cols)
    return MAP_PRESSURES.get(evaluate, (cols["wg_dc"], p_ac, p_bc), (model.shape, model.u_min, model.u_max, model.alpha,
                                                                      model.plateau_pct, model.hysteresis_pct,
                                                                      model.play_start))


def actuator_pressure(model, cols):
    """True actuator pressure p_wg (kPa) of ``model`` for the duty and feeding pressures in ``cols``."""
    p = map_pressure(model, cols)
    if model.delay_s <= 0.0:
        return p
    return DELAYED_PRESSURES.get(lambda: series.delayed(cols["t"], p, model.delay_s), (cols["t"], p),
                                 float(model.delay_s))


def predict_pressure(model, cols):
    """Measured actuator pressure p_wg (kPa) of ``model`` for the duty and feeding pressures in ``cols``."""
    return measured(model, "p_wg", cols, actuator_pressure(model, cols))


def true_actuator_pressure(model, cols):
    """The actuator pressure (kPa) the position sees: the measured p_wg less its sensor's pulsation, bias and gain,
    and, when that sensor lags and the duty and feeding pressures are logged, plus what the lag takes off the
    modelled pressure (the lag is not inverted on the noisy samples)."""
    p = unmeasured(model, "p_wg", cols)
    lag_s = model.sensor("p_wg").lag_s
    if lag_s > 0.0 and all(name in cols for name in ("wg_dc", "p_ac", "p_bc")):
        modelled = actuator_pressure(model, cols)
        p = p + modelled - sensor_lag(cols["t"], modelled, lag_s)
    return p


STATIC_POSITIONS = Memo(8)
POSITIONS = Memo(8)
TABLES = Memo(8)
"""The latest static positions (per actuator pressure, speed, Table 2.1, gain and offset), positions through the
dynamics, and speed-scheduled dynamics tables: a search over the dynamics or a sensor term reuses them."""


def actuator_position(model, cols, p_wg_kPa, fs_hz):
    """True wastegate position (%) of ``model`` for actuator pressure p_wg_kPa and speed in ``cols``."""
    static = static_position(model, cols, p_wg_kPa)
    N = cols["N"]
    return POSITIONS.get(lambda: position_dynamics(model, N, static, fs_hz), (static, N), (
        table_key(model.dyn_N, model.dyn_T, model.dyn_beta), model.close_ratio, model.slow_share, model.slow_T_s,
        float(fs_hz)))


def static_position(model, cols, p_wg_kPa):
    """Static wastegate position (%) of ``model``, eq 2.1 with its gain ratio, offset and drift, for actuator pressure
    p_wg_kPa and speed in ``cols``."""
    drift = model.drift

    def evaluate():
        """eq 2.1 per sample."""
        dp0 = np.array([model.dp0_kPa])
        ratio = np.array([model.gain_ratio])
        if drift is not None:
            shift = drift.slope * (cols[drift.signal] - drift.center)
            if drift.parameter == "p0":
                dp0 = dp0 + shift
            else:
                ratio = ratio * (1.0 + shift)
        return series.static_position(p_wg_kPa, cols["N"], model.pos_N, model.pos_k, model.pos_p0, ratio, dp0)

    arrays = (p_wg_kPa, cols["N"]) + (() if drift is None else (cols[drift.signal],))
    return STATIC_POSITIONS.get(evaluate, arrays, (table_key(model.pos_N, model.pos_k, model.pos_p0),
                                                   model.gain_ratio, model.dp0_kPa, drift))


def scheduled(N_rpm, axis, values):
    """The speed-scheduled table (axis rpm, values) at every sample of N_rpm."""
    return TABLES.get(lambda: series.table_series(N_rpm, axis, values), (N_rpm,), table_key(axis, values))


def position_dynamics(model, N_rpm, static, fs_hz):
    """Wastegate position (%): the static position through the dynamics eq 2.6 of ``model`` (and its slow mode) at
    the sample rate fs_hz (Hz), clipped to 0..100."""
    T = scheduled(N_rpm, model.dyn_N, model.dyn_T)
    beta = scheduled(N_rpm, model.dyn_N, model.dyn_beta)
    # the dynamics see each sample interval's mean static position: a zero-order hold of the samples
    # themselves would delay the input by half a sample
    midpoints = np.append(0.5 * (static[1:] + static[:-1]), static[-1])
    dt = 1.0 / fs_hz
    if model.close_ratio == 1.0:
        fast = series.lead_lag(midpoints, dt, T, beta)
    else:
        fast = series.directional_lead_lag(midpoints, dt, T, model.close_ratio, beta)
    if model.slow_share > 0.0:
        fast = (1.0 - model.slow_share) * fast + model.slow_share * slow_mode(midpoints, dt, model.slow_T_s)
    return np.clip(fast, 0.0, 100.0)


def slow_mode(x, dt_s, tau_s):
    """Response of 1/(tau_s s + 1) (s) to the zero-order-held x at step dt_s (s), at rest on x[0] (as lead_lag's
    output, it sees x up to the previous sample)."""
    return series.held_lag(x, float(dt_s), float(tau_s))


JUMP_KPA = 5.0
JUMP_NOISE = 6.0
"""An actuator pressure jump: a change from one sample to the next of at least JUMP_KPA (kPa) and JUMP_NOISE times
the noise of such a change; its timing is fitted where it can move the measured position by JUMP_NOISE times the
position's noise."""
RESPONSE_WINDOW_T = 8.0
"""Time constants (the slowest of the dynamics, slow mode, sensor lag) of the position's pulse response followed."""
JUMPS = Memo(4)
"""The latest jump indices per actuator pressure series."""


def pressure_jumps(p_wg_kPa):
    """Indices j of the actuator pressure jumps (JUMP_KPA, JUMP_NOISE): between samples j and j + 1."""
    def evaluate():
        """The jumps of the series."""
        step = max(JUMP_KPA, JUMP_NOISE * np.sqrt(2.0) * series_noise(p_wg_kPa))
        return np.flatnonzero(np.abs(np.diff(p_wg_kPa)) >= step).astype(np.int64)

    return JUMPS.get(evaluate, (p_wg_kPa,), ())


NOISE_GAINS = Memo(4)
"""The latest noise gains of the position per speed series and dynamics."""
NOISE_GAIN_STEP = 0.01
"""Resolution of the dynamics (relative for T, absolute for beta) the noise gain is computed at."""


def noise_gains(model, N_rpm, dt_s):
    """series.noise_gain of ``model``'s position dynamics and wg_pos sensor at every sample of N_rpm (rpm), step dt_s
    (s): computed once per distinct (T, beta) at NOISE_GAIN_STEP."""
    sensor = model.sensor("wg_pos")

    def evaluate():
        """The gains per sample."""
        T = scheduled(N_rpm, model.dyn_N, model.dyn_T)
        beta = scheduled(N_rpm, model.dyn_N, model.dyn_beta)
        level_T = np.round(np.log(T) / NOISE_GAIN_STEP).astype(np.int64)
        level_beta = np.round(beta / NOISE_GAIN_STEP).astype(np.int64)
        key = level_T * 1_000_003 + level_beta
        starts = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])  # runs of one level (speed holds)
        _, first, back = np.unique(key[starts], return_index=True, return_inverse=True)
        T_u = np.exp(level_T[starts[first]] * NOISE_GAIN_STEP)
        gains = series.noise_gain(dt_s, T_u, level_beta[starts[first]] * NOISE_GAIN_STEP, float(model.close_ratio),
                                  float(model.slow_share), float(model.slow_T_s), float(sensor.gain),
                                  float(sensor.lag_s), response_window(model, T_u, dt_s))
        return np.repeat(gains[back], np.diff(np.r_[starts, key.size]))

    return NOISE_GAINS.get(evaluate, (N_rpm,), (table_key(model.dyn_N, model.dyn_T, model.dyn_beta), model.close_ratio,
                                               model.slow_share, model.slow_T_s, sensor.gain, sensor.lag_s, dt_s))


def response_window(model, T_s, dt_s):
    """Samples (>= 2) over which the position's pulse response is followed: RESPONSE_WINDOW_T of its slowest time
    constant (dynamics T_s, the slow mode, the sensor's lag) at step dt_s (s)."""
    slowest = max(float(T_s.max()) * max(model.close_ratio, 1.0), model.slow_T_s if model.slow_share > 0 else 0.0,
                  model.sensor("wg_pos").lag_s)
    return int(np.ceil(RESPONSE_WINDOW_T * slowest / dt_s)) + 2


def timed_jumps(sub, model, p_wg_kPa, position):
    """``position`` (%, clipped to 0..100) of ``model`` with each jump of p_wg_kPa (kPa) placed at the time within its
    sample interval that fits the measured wg_pos on the submodel's training samples best (series.jump_timing),
    where that timing can move the position by JUMP_NOISE times its noise: a logged step does not say where between
    two samples it came, and eq 2.6 moves fast enough to show it. Only on a cross-validated (short) record, whose
    estimate rests on a few steps: on a time-split record the timings average out over its many steps, and its
    whole-record fits stay within the time budget."""
    if not sub.scheme.refit:
        return position
    jumps = pressure_jumps(p_wg_kPa)
    if jumps.size == 0 or not sub.train.any():
        return position
    cols, dt_s = sub.data, 1.0 / sub.data.fs_hz
    static = static_position(model, cols, p_wg_kPa)
    T = scheduled(cols["N"], model.dyn_N, model.dyn_T)
    beta = scheduled(cols["N"], model.dyn_N, model.dyn_beta)
    sensor = model.sensor("wg_pos")
    window = response_window(model, T, dt_s)
    residual = cols["wg_pos"] - measured(model, "wg_pos", cols, position)
    free = (position > 0.0) & (position < 100.0)
    change = series.jump_timing(residual, sub.train, jumps, static[jumps + 1] - static[jumps], dt_s, T, beta,
                                float(model.close_ratio), float(model.slow_share), float(model.slow_T_s), free,
                                float(sensor.gain), float(sensor.lag_s), window,
                                JUMP_NOISE * series_noise(cols["wg_pos"]))
    return np.clip(position + change, 0.0, 100.0)


def predict_position(model, cols, p_wg_kPa, fs_hz):
    """Measured wastegate position wg_pos (%) of ``model`` for actuator pressure p_wg_kPa and speed in ``cols``."""
    return measured(model, "wg_pos", cols, actuator_position(model, cols, p_wg_kPa, fs_hz))



class PressureModel(Submodel):
    """Actuator pressure p_wg (kPa) from duty and feeding pressures: hysteresis, map eq 2.4/2.5, delay."""

    def unsensed(self, model):
        """True p_wg (kPa) of ``model`` over the whole record, before its sensor."""
        return actuator_pressure(model, self.data)

    def predict(self, model):
        """Predicted measured p_wg (kPa) over the whole record."""
        return measured(model, "p_wg", self.data, self.unsensed(model))

    def free_parameters(self, model):
        """(names, start, lower, upper) of the free parameters: u_max (%)."""
        return ("u_max",), [model.u_max], [model.u_min + model.plateau_pct + 5.0], [100.0]


class PositionModel(Submodel):
    """Wastegate position wg_pos (%) from p_wg (kPa): eq 2.1 with gain ratio and drift, dynamics eq 2.6; each jump of
    p_wg placed at its least-squares time within its sample interval (fitted on the training samples)."""

    def position_input(self, model):
        """The actuator pressure (kPa) the position follows: the measured p_wg less its sensor terms."""
        return true_actuator_pressure(model, self.data)

    def unsensed(self, model):
        """True wg_pos (%) of ``model`` over the whole record, before its sensor."""
        p_wg = self.position_input(model)
        return timed_jumps(self, model, p_wg, actuator_position(model, self.data, p_wg, self.data.fs_hz))

    def static_shifted(self, model, p_wg_kPa, shift_kPa):
        """Static position (%) of ``model`` (eq 2.1, its gain and offset, without a drift) at p_wg_kPa + shift_kPa."""
        return series.static_position(p_wg_kPa + shift_kPa, self.data["N"], model.pos_N, model.pos_k, model.pos_p0,
                                      np.array([model.gain_ratio]), np.array([model.dp0_kPa]))

    def input_noise(self, model):
        """Expected share (%^2) of every sample's squared error that the white noise of the measured p_wg
        (series_noise) adds: its variance through the slope of eq 2.1 over the noise's range (the secant over one
        standard deviation each way: none where the position is saturated, less at the edge), the interval means,
        eq 2.6 and the sensor (series.noise_gain). Only on a cross-validated record, as timed_jumps."""
        if not self.scheme.refit:
            return None
        p_wg = self.position_input(model)
        sigma = series_noise(p_wg)
        if sigma <= 0.0:
            return None
        cols, dt_s = self.data, 1.0 / self.data.fs_hz
        slope = (self.static_shifted(model, p_wg, sigma) - self.static_shifted(model, p_wg, -sigma)) / (2.0 * sigma)
        position = actuator_position(model, cols, p_wg, self.data.fs_hz)
        slope[(position <= 0.0) | (position >= 100.0)] = 0.0
        return sigma * sigma * slope * slope * noise_gains(model, cols["N"], dt_s)

    def predict(self, model):
        """Predicted measured wg_pos (%) over the whole record."""
        return measured(model, "wg_pos", self.data, self.unsensed(model))

    def free_parameters(self, model):
        """(names, start, lower, upper) of the free parameters: the opening-pressure offset dp0_kPa."""
        return ("dp0_kPa",), [model.dp0_kPa], [-60.0], [60.0]


class DutyPositionModel(PositionModel):
    """Wastegate position wg_pos (%) from the duty when p_wg is not measured: pressure and position in one path."""

    through = ("p_wg", "wg_pos")

    def position_input(self, model):
        """The actuator pressure (kPa) the position follows: the modelled (true) one."""
        return actuator_pressure(model, self.data)

    def input_noise(self, model):
        """None: the modelled actuator pressure carries no sensor noise."""
        return None

    def free_parameters(self, model):
        """(names, start, lower, upper) of the free parameters: u_max (%) and dp0_kPa, and the factor supply_scale on the
        simulated supply pressure's rise where the record logs no p_ac to feed the map."""
        names, x0, lower, upper = (["u_max", "dp0_kPa"], [model.u_max, model.dp0_kPa],
                                   [model.u_min + model.plateau_pct + 5.0, -60.0], [100.0, 60.0])
        if self.data.estimated.get("p_ac") == FREE_SUPPLY:
            names.append("supply_scale")
            x0.append(1.0 if model.supply_scale is None else model.supply_scale)
            lower.append(SUPPLY_SCALE_RANGE[0])
            upper.append(SUPPLY_SCALE_RANGE[1])
        return tuple(names), x0, lower, upper


@dataclass
class BoostModel(Submodel):
    """A plant output (p_ic, p_im kPa, m_air kg/s, w_tc rad/s): the plant simulated on the data's wg_dc, N, throttle
    and ambient with the actuator as extended, then the signal's sensor terms (bias, lag, pulsation)."""

    WARMUP_S = 2.0
    """Samples of the first seconds of every record are left out (the simulation starts from steady state)."""

    plant: object = None
    cache: dict = None
    """Simulations shared by the submodels of one dataset: {model key: {output: series}}, the CACHED latest."""
    CACHED = 4
    """Simulations kept: the nominal and the extended actuator, and the candidates between (one hour at 80 Hz
    is 9 MB each)."""
    resolution: dict = None
    """Input resolutions shared by the submodels of one dataset: {output: signal units}."""
    duty_noise: dict = None
    """The duty noise's responses shared by the submodels of one dataset (duty_noise_responses)."""

    def __post_init__(self):
        """Masks without the first WARMUP_S seconds of every record; the plant; the shared caches."""
        super().__post_init__()
        self.plant = self.plant or load_plant_parameters()
        self.cache = {} if self.cache is None else self.cache
        self.resolution = {} if self.resolution is None else self.resolution
        self.duty_noise = {} if self.duty_noise is None else self.duty_noise

    def restriction(self):
        """All but the first WARMUP_S seconds of every record."""
        return super().restriction() & (self.data.since_record_start() >= self.WARMUP_S)

    def unsensed(self, model):
        """The true output of the plant running the actuator of ``model``, before its sensor."""
        return self.simulate(model)[self.signal]

    def simulate(self, model):
        """Sensor-free plant outputs {PLANT_OUTPUTS name: series} of the actuator of ``model`` on the data's inputs."""
        overrides = actuator_overrides(model)
        key = repr(sorted(overrides.items()))
        if key in self.cache:
            held = self.cache.pop(key)
            self.cache[key] = held.result() if isinstance(held, Future) else held  # the latest used last
            return self.cache[key]
        out = self.run_plant(overrides, ramped=True)
        self.keep(key, out)
        return out

    def prefetch(self, model):
        """Start simulate(model) in a second thread; the first call of simulate(model) takes its result (or its
        exception)."""
        overrides = actuator_overrides(model)
        key = repr(sorted(overrides.items()))
        if key in self.cache:
            return
        future = Future()

        def run():
            """The simulation, its outcome set on the future."""
            try:
                future.set_result(self.run_plant(overrides, ramped=True))
            except BaseException as error:  # handed to the caller of simulate
                future.set_exception(error)

        threading.Thread(target=run, name="plant simulation", daemon=True).start()
        self.keep(key, future)

    def keep(self, key, outputs):
        """Hold the simulation ``outputs`` (or the future of them) under ``key``, the oldest dropped beyond CACHED."""
        while len(self.cache) >= self.CACHED:
            del self.cache[next(iter(self.cache))]
        self.cache[key] = outputs

    def run_plant(self, overrides, ramped, parts=None, duty_pct=None):
        """Sensor-free plant outputs of the plant with actuator ``overrides`` over the records ``parts`` (default
        all; NaN elsewhere); the logged inputs linear between samples (``ramped``) or held from one to the next;
        the duty ``duty_pct`` (%, default the logged wg_dc)."""
        sensor_free = {"sensor.p_ic_bias_kPa": 0.0, "sensor.p_ic_lag_s": 0.0, "sensor.pulsation_kPa": 0.0}
        plant = self.plant.with_overrides(dict(overrides, **sensor_free), "analysis model")
        return plant_on_record(plant, self.data, PLANT_OUTPUTS, duty_pct, ramped, parts)

    def input_resolution(self):
        """Mean change (signal units) of the nominal output when the inputs are held instead of linear between samples,
        over the first RESOLUTION_S of the first record: an offset this large may come from how the inputs moved
        between samples (sparse logs)."""
        if not self.resolution:
            first = self.data.records()[0]
            part = replace(first, stop=min(first.stop, first.start + int(RESOLUTION_S * self.data.fs_hz)))
            overrides = actuator_overrides(self.nominal)
            ramped, held = (self.run_plant(overrides, r, (part,)) for r in (True, False))
            rows = np.zeros(len(self.data), dtype=bool)
            rows[part.start:part.stop] = True
            rows &= self.usable
            self.resolution.update({name: abs(float(np.mean((ramped[name] - held[name])[rows]))) if rows.any()
                                    else 0.0 for name in PLANT_OUTPUTS})
        return self.resolution[self.signal]

    def predict(self, model):
        """Predicted measured output: the simulated one through its sensor (bias, lag, pulsation)."""
        return measured(model, self.signal, self.data, self.unsensed(model))

    def input_noise(self, model):
        """Expected share (signal units squared) of every sample's squared error that the white noise of the logged
        duty adds: a log too slow to resolve the ECU's duty noise holds each noisy sample for a whole interval, and
        the simulated plant answers what the real one averaged away. The plant's answers (duty_noise_responses)
        through the sensor's gain and lag of ``model``, squared and averaged over the combs' spacing."""
        responses, spacing = self.duty_noise_responses()
        if not responses:
            return None
        sensor = model.sensor(self.signal)
        total = sum(sensor_lag(self.data["t"], r[self.signal], sensor.lag_s) ** 2 for r in responses)
        return sensor.gain * sensor.gain * spacing / len(responses) * centred_mean(total, spacing)

    def duty_noise_responses(self):
        """([{output: change of the plant's output}], comb spacing in samples): the nominal plant's answers to the
        logged duty's white noise (Dataset.noise) put back as +-1 standard deviation at the moving samples
        (noise.moving_samples; not a record's first) of interleaved combs NOISE_SPACING_S apart (NOISE_IMPULSES: the
        answers to one comb hardly overlap, their sum of squares is the sum of each one's). No answers below
        MIN_DUTY_NOISE_PCT."""
        if "responses" not in self.duty_noise:
            d = self.data
            sigma = d.noise("wg_dc")
            moving = moving_samples(d["wg_dc"])
            moving[[part.start for part in d.records()]] = False  # the plant starts at rest on a record's first duty
            spacing = max(NOISE_SIMULATIONS, int(np.ceil(NOISE_SPACING_S * d.fs_hz)))
            responses = []
            if sigma >= MIN_DUTY_NOISE_PCT and moving.any():
                base = self.simulate(self.nominal)
                index = np.arange(len(d))
                signs = np.random.default_rng(0).choice([-1.0, 1.0], len(d))
                most = min(NOISE_SIMULATIONS, int(NOISE_BUDGET_S * d.fs_hz / len(d)))
                combs = max(1, min(most, int(np.ceil(NOISE_IMPULSES * spacing / moving.sum()))))
                for comb in range(combs):
                    hit = moving & (index % spacing == comb * spacing // combs)
                    out = self.run_plant(actuator_overrides(self.nominal), True,
                                         duty_pct=d["wg_dc"] + sigma * signs * hit)
                    responses.append({name: np.nan_to_num(out[name] - base[name]) for name in PLANT_OUTPUTS})
            self.duty_noise.update(responses=responses, spacing=spacing)
        return self.duty_noise["responses"], self.duty_noise["spacing"]

    def free_parameters(self, model):
        """The plant outputs have no free parameter of their own."""
        return (), [], [], []


def estimate_feeds(data, plant_params=None):
    """Add the feeding pressures p_ac, p_bc the record lacks from p_ic, p_amb (with a warning, once); where p_ac has
    nothing to be estimated from and the record has duty and position without p_wg, the plant model's p_ac on the
    record's inputs, scaled by a free factor (FREE_SUPPLY); return {column: how} of every estimated column."""
    for name, source, offset_kPa, how in ESTIMATED_FEEDS:
        if name not in data and source in data:
            data.columns[name] = data[source] + offset_kPa
            data.estimated[name] = how
            data.warnings.append(f"{data.source}: no column {name!r}: estimated as {how}")
    if "p_ac" not in data and all(c in data for c in ("wg_dc", "wg_pos", "N")) and "p_wg" not in data:
        plant = plant_params or load_plant_parameters()
        data.columns["p_ac"] = plant_on_record(plant, data, ("p_ac",))["p_ac"]
        data.estimated["p_ac"] = FREE_SUPPLY
        data.warnings.append(f"{data.source}: no column 'p_ac' nor 'p_ic': p_ac is {FREE_SUPPLY}")
    return dict(data.estimated)


def build(data, scheme, plant_params=None, calibration=None):
    """Submodels the data allow, judged by ``scheme`` (plant outputs on ``plant_params``, feedforward with ``calibration``).

    Returns ({name: submodel}, {name: missing columns}, {column: how it was estimated}).
    """
    estimated = estimate_feeds(data, plant_params)
    if "wg_dc" in data and "u_ff" in data:
        data.columns["u_fb"] = data["wg_dc"] - data["u_ff"]
    plant_inputs = ("wg_dc", "N", "throttle", "p_amb", "T_amb")
    specs = [("pressure", PressureModel, "p_wg", ("wg_dc", "p_ac", "p_bc")),
             ("position", PositionModel, "wg_pos", ("p_wg", "N"))]
    if "p_wg" not in data:
        specs.append(("duty_position", DutyPositionModel, "wg_pos", ("wg_dc", "p_ac", "p_bc", "N")))
    specs += [("boost", BoostModel, "p_ic", plant_inputs), ("manifold", BoostModel, "p_im", plant_inputs),
              ("air_mass", BoostModel, "m_air", plant_inputs), ("shaft_speed", BoostModel, "w_tc", plant_inputs),
              ("compressor_outlet", BoostModel, "p_ac", plant_inputs), ("compressor_inlet", BoostModel, "p_bc", plant_inputs),
              ("feedforward", FeedforwardModel, "u_fb", ("p_ref", "p_ic", "N", "wg_dc", "u_ff"))]
    built, missing, cache, resolution, duty_noise = {}, {}, {}, {}, {}
    for name, cls, signal, needed in specs:
        absent = [c for c in (signal,) + needed if c not in data and c not in DERIVED]
        if cls is BoostModel and signal in FEEDS and (signal in estimated or "p_ic" not in data):
            continue  # a feeding pressure is compared where it is logged and the boost it follows is too
        if absent:
            if cls is BoostModel and signal != "p_ic":
                continue  # an optional plant output: compared when measured
            missing[name] = absent
        elif cls is BoostModel:
            built[name] = cls(name, signal, needed, data, scheme, plant=plant_params, cache=cache,
                             resolution=resolution, duty_noise=duty_noise)
        elif cls is FeedforwardModel:
            built[name] = cls(name, signal, needed, data, scheme, calibration=calibration, plant=plant_params,
                              plant_given=plant_params is not None)
        else:
            built[name] = cls(name, signal, needed, data, scheme)
    if "duty_position" in built:
        missing.pop("pressure", None)
        missing.pop("position", None)
    return built, missing, estimated
