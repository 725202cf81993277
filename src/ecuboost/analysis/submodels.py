"""Actuator submodels (pressure, position, duty -> position) fitted on whole records, and build().
"""


import numpy as np

from ecuboost.analysis import series
from ecuboost.analysis.boost import BoostModel
from ecuboost.analysis.feedforward import FeedforwardModel
from ecuboost.analysis.noise import series_noise
from ecuboost.analysis.memo import Memo, table_key
from ecuboost.analysis.replay import plant_on_record
from ecuboost.analysis.sensing import feeding_pressure, measured, sensor_lag, unmeasured
from ecuboost.analysis.submodel import Submodel
from ecuboost.numeric import SHAPES
from ecuboost.plant import load_plant_parameters
from ecuboost.plant.parameters import SLOW_DIRECTIONS

DERIVED = ("u_fb",)
"""Columns build() derives from others; a missing one is reported through its sources."""
FEEDS = ("p_ac", "p_bc")
"""Pressures before and after the compressor (kPa): they feed the solenoid, and the plant predicts them."""
ESTIMATED_FEEDS = (("p_ac", "p_ic", 5.0, "p_ic + 5 kPa (the intercooler's pressure drop, thesis 2.4)"),
                   ("p_bc", "p_amb", -1.0, "p_amb - 1 kPa (the air filter's pressure drop)"))
"""(feeding pressure, the column it is estimated from, offset kPa, how) when the record lacks it."""
FREE_SUPPLY = ("the plant model's p_ac on the record's inputs, its rise above p_amb times a factor fitted on the "
               "duty -> position path (supply_scale, a free parameter)")
FREE_SUPPLY_FROM_P_IM = ("the logged p_im, its rise above p_amb times a factor fitted on the duty -> position path "
                         "(supply_scale, a free parameter)")
"""How p_ac is estimated on a duty -> position record without p_ac, p_ic, p_wg: from p_im if logged, else simulated."""
STANDARD_P_AMB_KPA = 101.3
"""Ambient pressure (kPa) of a duty -> position record that logs none, as the simulated supply assumes."""
SUPPLY_SCALE_RANGE = (0.2, 5.0)
"""Bounds of the free factor on the simulated supply pressure's rise."""


MAP_PRESSURES = Memo(8)
DELAYED_PRESSURES = Memo(8)
"""Cache of the latest map pressures and delayed series, reused by delay and sensor searches."""


def map_pressure(model, cols):
    """p_wg (kPa) of ``model`` before the transport delay."""
    def evaluate():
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
    """True p_wg (kPa) of ``model``."""
    p = map_pressure(model, cols)
    if model.delay_s <= 0.0:
        return p
    return DELAYED_PRESSURES.get(lambda: series.delayed(cols["t"], p, model.delay_s), (cols["t"], p),
                                 float(model.delay_s))


def predict_pressure(model, cols):
    """Measured p_wg (kPa) of ``model``."""
    return measured(model, "p_wg", cols, actuator_pressure(model, cols))


def true_actuator_pressure(model, cols):
    """p_wg (kPa) the position sees: measured less sensor terms, lag added back from the model."""
    p = unmeasured(model, "p_wg", cols)
    lag_s = model.sensor("p_wg").lag_s
    if lag_s > 0.0 and all(name in cols for name in ("wg_dc", "p_ac", "p_bc")):
        modelled = actuator_pressure(model, cols)
        p = p + modelled - sensor_lag(cols["t"], modelled, lag_s)
    return p


STATIC_POSITIONS = Memo(8)
POSITIONS = Memo(8)
TABLES = Memo(8)
"""Cache of the latest static positions, dynamics outputs and speed-scheduled tables."""


def actuator_position(model, cols, p_wg_kPa, fs_hz):
    """True wg_pos (%) of ``model``."""
    static = static_position(model, cols, p_wg_kPa)
    N = cols["N"]
    return POSITIONS.get(lambda: position_dynamics(model, N, static, fs_hz), (static, N), (
        table_key(model.dyn_N, model.dyn_T, model.dyn_beta), model.close_ratio, model.slow_share, model.slow_T_s,
        model.slow_direction, float(fs_hz)))


def static_position(model, cols, p_wg_kPa):
    """Static wg_pos (%) of ``model``: eq 2.1 with gain ratio, offset and drift."""
    drift = model.drift

    def evaluate():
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
    """Speed-scheduled table (axis rpm, values) at each sample of N_rpm."""
    return TABLES.get(lambda: series.table_series(N_rpm, axis, values), (N_rpm,), table_key(axis, values))


def position_dynamics(model, N_rpm, static, fs_hz):
    """wg_pos (%, 0..100): static position through eq 2.6 and the slow mode."""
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
        slow = slow_mode(midpoints, dt, model.slow_T_s, model.slow_direction, T, model.close_ratio)
        fast = (1.0 - model.slow_share) * fast + model.slow_share * slow
    return np.clip(fast, 0.0, 100.0)


def slow_mode(x, dt_s, tau_s, direction="both", T_s=None, close_ratio=1.0):
    """One-way 1/(tau_s s + 1) of held x at dt_s (s); the fast lag the other way."""
    if direction == "both":
        return series.held_lag(x, float(dt_s), float(tau_s))
    return series.directional_held_lag(x, float(dt_s), float(tau_s), T_s, float(close_ratio), direction == "closing")


JUMP_KPA = 5.0
JUMP_NOISE = 6.0
"""A p_wg jump: a step >= JUMP_KPA (kPa) and JUMP_NOISE times its noise; timed where it moves wg_pos that much."""
RESPONSE_WINDOW_T = 8.0
"""Time constants (the slowest of the dynamics, slow mode, sensor lag) of the position's pulse response followed."""
JUMPS = Memo(4)
"""The latest jump indices per actuator pressure series."""


def pressure_jumps(p_wg_kPa):
    """Indices j of the p_wg jumps, between samples j and j + 1."""
    def evaluate():
        step = max(JUMP_KPA, JUMP_NOISE * np.sqrt(2.0) * series_noise(p_wg_kPa))
        return np.flatnonzero(np.abs(np.diff(p_wg_kPa)) >= step).astype(np.int64)

    return JUMPS.get(evaluate, (p_wg_kPa,), ())


NOISE_GAINS = Memo(4)
"""The latest noise gains of the position per speed series and dynamics."""
NOISE_GAIN_STEP = 0.01
"""Resolution of the dynamics (relative for T, absolute for beta) the noise gain is computed at."""


def noise_gains(model, N_rpm, dt_s):
    """series.noise_gain per sample of N_rpm (rpm), once per distinct (T, beta)."""
    sensor = model.sensor("wg_pos")

    def evaluate():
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
                                  float(sensor.lag_s), response_window(model, T_u, dt_s),
                                  SLOW_DIRECTIONS[model.slow_direction])
        return np.repeat(gains[back], np.diff(np.r_[starts, key.size]))

    return NOISE_GAINS.get(evaluate, (N_rpm,), (table_key(model.dyn_N, model.dyn_T, model.dyn_beta), model.close_ratio,
                                               model.slow_share, model.slow_T_s, model.slow_direction, sensor.gain,
                                               sensor.lag_s, dt_s))


def response_window(model, T_s, dt_s):
    """Samples (>= 2) in RESPONSE_WINDOW_T slowest time constants."""
    slowest = max(float(T_s.max()) * max(model.close_ratio, 1.0), model.slow_T_s if model.slow_share > 0 else 0.0,
                  model.sensor("wg_pos").lag_s)
    return int(np.ceil(RESPONSE_WINDOW_T * slowest / dt_s)) + 2


def timed_jumps(sub, model, p_wg_kPa, position):
    """``position`` (%) with each p_wg jump at its least-squares time; cross-validated records only."""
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
                                JUMP_NOISE * series_noise(cols["wg_pos"]), SLOW_DIRECTIONS[model.slow_direction])
    return np.clip(position + change, 0.0, 100.0)


def predict_position(model, cols, p_wg_kPa, fs_hz):
    """Measured wg_pos (%) of ``model``."""
    return measured(model, "wg_pos", cols, actuator_position(model, cols, p_wg_kPa, fs_hz))



class PressureModel(Submodel):
    """p_wg (kPa) from duty and feeding pressures: hysteresis, map eq 2.4/2.5, delay."""

    def unsensed(self, model):
        """True p_wg (kPa), before its sensor."""
        return actuator_pressure(model, self.data)

    def predict(self, model):
        """Measured p_wg (kPa)."""
        return measured(model, "p_wg", self.data, self.unsensed(model))

    def free_parameters(self, model):
        """Free parameters: u_max (%)."""
        return ("u_max",), [model.u_max], [model.u_min + model.plateau_pct + 5.0], [100.0]


class PositionModel(Submodel):
    """wg_pos (%) from p_wg (kPa): eq 2.1 with gain ratio and drift, eq 2.6, p_wg jumps timed."""

    def position_input(self, model):
        """p_wg (kPa) the position follows: measured less its sensor terms."""
        return true_actuator_pressure(model, self.data)

    def unsensed(self, model):
        """True wg_pos (%), before its sensor."""
        p_wg = self.position_input(model)
        return timed_jumps(self, model, p_wg, actuator_position(model, self.data, p_wg, self.data.fs_hz))

    def static_shifted(self, model, p_wg_kPa, shift_kPa):
        """Static wg_pos (%), eq 2.1 without drift, at p_wg_kPa + shift_kPa."""
        return series.static_position(p_wg_kPa + shift_kPa, self.data["N"], model.pos_N, model.pos_k, model.pos_p0,
                                      np.array([model.gain_ratio]), np.array([model.dp0_kPa]))

    def input_noise(self, model):
        """Share (%^2) of each sample's squared error from p_wg's white noise; cross-validated records only."""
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
        """Measured wg_pos (%)."""
        return measured(model, "wg_pos", self.data, self.unsensed(model))

    def free_parameters(self, model):
        """Free parameters: dp0_kPa."""
        return ("dp0_kPa",), [model.dp0_kPa], [-60.0], [60.0]


class DutyPositionModel(PositionModel):
    """wg_pos (%) from the duty where p_wg is not logged: pressure and position in one path."""

    through = ("p_wg", "wg_pos")

    def position_input(self, model):
        """p_wg (kPa) the position follows: the modelled one."""
        return actuator_pressure(model, self.data)

    def input_noise(self, model):
        """None: the modelled p_wg has no sensor noise."""
        return None

    def free_parameters(self, model):
        """Free parameters: u_max (%), dp0_kPa, supply_scale if p_ac has one."""
        names, x0, lower, upper = (["u_max", "dp0_kPa"], [model.u_max, model.dp0_kPa],
                                   [model.u_min + model.plateau_pct + 5.0, -60.0], [100.0, 60.0])
        if self.data.estimated.get("p_ac") in (FREE_SUPPLY, FREE_SUPPLY_FROM_P_IM):
            names.append("supply_scale")
            x0.append(1.0 if model.supply_scale is None else model.supply_scale)
            lower.append(SUPPLY_SCALE_RANGE[0])
            upper.append(SUPPLY_SCALE_RANGE[1])
        return tuple(names), x0, lower, upper


def estimate_feeds(data, plant_params=None):
    """Add the feeding pressures the record lacks, warning each; return {column: how}."""
    free_supply = "p_ac" not in data and "p_ic" not in data and "p_wg" not in data and all(
        c in data for c in ("wg_dc", "wg_pos", "N"))
    if free_supply and "p_amb" not in data:
        data.columns["p_amb"] = np.full(len(data), STANDARD_P_AMB_KPA)
        data.estimated["p_amb"] = f"{STANDARD_P_AMB_KPA:g} kPa (the standard atmosphere; supply_scale takes its error)"
        data.warnings.append(f"{data.source}: no column 'p_amb': estimated as {data.estimated['p_amb']}")
    for name, source, offset_kPa, how in ESTIMATED_FEEDS:
        if name not in data and source in data:
            data.columns[name] = data[source] + offset_kPa
            data.estimated[name] = how
            data.warnings.append(f"{data.source}: no column {name!r}: estimated as {how}")
    if free_supply and "p_im" in data:
        data.columns["p_ac"] = np.array(data["p_im"], dtype=float)
        data.estimated["p_ac"] = FREE_SUPPLY_FROM_P_IM
    elif free_supply:
        plant = plant_params or load_plant_parameters()
        data.columns["p_ac"] = plant_on_record(plant, data, ("p_ac",))["p_ac"]
        data.estimated["p_ac"] = FREE_SUPPLY
    if free_supply:
        data.warnings.append(f"{data.source}: no column 'p_ac' nor 'p_ic': p_ac is {data.estimated['p_ac']}")
    return dict(data.estimated)


def build(data, scheme, plant_params=None, calibration=None):
    """({name: submodel}, {name: missing columns}, {column: how estimated}) by ``scheme``."""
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
