"""Run each actuator submodel on the data's own inputs and fit its free parameters on a training split.

Pressure submodel: inputs wg_dc (%), p_ac, p_bc (kPa) -> p_wg (kPa); free parameter u_max (%).
Position submodel: inputs p_wg (kPa), N (rpm) -> wg_pos (%); free parameter dp0_kPa (opening-pressure
offset). Boost submodel: inputs wg_dc (%), N (rpm), throttle (%), p_amb (kPa), T_amb (K) -> p_ic (kPa),
the plant simulated open loop with the (extended) actuator model, then the p_ic sensor terms.
Feedforward check (closed-loop data): the feedback share wg_dc - u_ff (% duty) at steady state.
Every other parameter keeps its nominal value unless a supported effect changes it.
"""

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares
from scipy.signal import cont2discrete, lfilter, lfilter_zi

from ecuboost.analysis import series
from ecuboost.analysis.model import actuator_overrides
from ecuboost.errors import DataFormatError
from ecuboost.plant import load_plant_parameters
from ecuboost.numeric import SHAPES
from ecuboost.sim.schedule import Schedule
from ecuboost.sim.simulate import simulate_open_loop
from ecuboost.numeric.sensors import pulsation_frequency_Hz

DERIVED = ("u_fb",)
"""Columns build() derives from others; a missing one is reported through its sources."""
BLOCK_S = 6.0
"""Length (s) of the alternating blocks of the time split: two blocks train, the third is held out."""


def split(t_s, valid):
    """Training and held-out masks over t_s (s): 6 s blocks, two of every three train, the third held out."""
    block = np.floor((t_s - t_s[0]) / BLOCK_S).astype(np.int64)
    heldout = (block % 3) == 2
    return valid & ~heldout, valid & heldout


def pulsation_phase(t_s, N_rpm):
    """Exhaust-valve phase (rad) integrated (trapezoids) from N/30 Hz (4 cylinders, four-stroke, section 2.2.1)."""
    f = pulsation_frequency_Hz(N_rpm)
    steps = 0.5 * (f[1:] + f[:-1]) * np.diff(t_s)
    return 2.0 * np.pi * np.concatenate(([0.0], np.cumsum(steps)))


def sensor_lag(t_s, x, tau_s):
    """First-order lag 1/(tau s + 1) (tau_s in s) of the sampled signal x, FOH-discretised, at rest on x[0]."""
    if tau_s <= 0.0:
        return x
    dt = float(t_s[1] - t_s[0])
    b, a, _ = cont2discrete(([1.0], [tau_s, 1.0]), dt, method="foh")
    b = np.ravel(b)
    y, _ = lfilter(b, a, x, zi=lfilter_zi(b, a) * x[0])
    return y


def steady_segments(N_rpm, tol_rpm=20.0):
    """Segment number of every sample: a new segment starts where speed jumps by more than tol_rpm (rpm)."""
    return np.concatenate(([0], np.cumsum(np.abs(np.diff(N_rpm)) > tol_rpm)))


def pulsation_term(cols, ab):
    """Pulsation a*sin(phase) + b*cos(phase) (signal units), a and b per sample (or None: no pulsation)."""
    if ab is None:
        return 0.0
    a, b = ab
    phase = pulsation_phase(cols["t"], cols["N"])
    return a * np.sin(phase) + b * np.cos(phase)


def measured(model, signal, cols, x):
    """What the sensor of ``signal`` reads for the true series x: bias, first-order lag, then pulsation."""
    sensor = model.sensor(signal)
    return sensor_lag(cols["t"], x + sensor.bias, sensor.lag_s) + pulsation_term(cols, sensor.pulsation)


def unmeasured(model, signal, cols):
    """The measured ``signal`` with its sensor's pulsation and bias taken off (the lag is not inverted)."""
    sensor = model.sensor(signal)
    return cols[signal] - pulsation_term(cols, sensor.pulsation) - sensor.bias


def actuator_pressure(model, cols):
    """True actuator pressure p_wg (kPa) of ``model`` for the duty and feeding pressures in ``cols``."""
    u = cols["wg_dc"]
    if model.hysteresis_pct > 0.0:
        u = series.play(u, model.hysteresis_pct)
    p = series.pressure_series(SHAPES[model.shape], u, cols["p_ac"], cols["p_bc"], model.u_min, model.u_max,
                               model.alpha, model.plateau_pct)
    return series.delayed(cols["t"], p, model.delay_s)


def predict_pressure(model, cols):
    """Measured actuator pressure p_wg (kPa) of ``model`` for the duty and feeding pressures in ``cols``."""
    return measured(model, "p_wg", cols, actuator_pressure(model, cols))


def actuator_position(model, cols, p_wg_kPa, fs_hz):
    """True wastegate position (%) of ``model`` for actuator pressure p_wg_kPa and speed in ``cols``."""
    n = p_wg_kPa.size
    dp0 = np.full(n, model.dp0_kPa)
    ratio = np.full(n, model.gain_ratio)
    drift = model.drift
    if drift is not None:
        shift = drift.slope * (cols[drift.signal] - drift.center)
        if drift.parameter == "p0":
            dp0 += shift
        else:
            ratio *= 1.0 + shift
    N = cols["N"]
    static = series.static_position(p_wg_kPa, N, model.pos_N, model.pos_k, model.pos_p0, ratio, dp0)
    T = np.interp(N, model.dyn_N, model.dyn_T)
    beta = np.interp(N, model.dyn_N, model.dyn_beta)
    # the dynamics see each sample interval's mean static position: a zero-order hold of the samples
    # themselves would delay the input by half a sample
    midpoints = np.append(0.5 * (static[1:] + static[:-1]), static[-1])
    return np.clip(series.lead_lag(midpoints, 1.0 / fs_hz, T, beta), 0.0, 100.0)


def predict_position(model, cols, p_wg_kPa, fs_hz):
    """Measured wastegate position wg_pos (%) of ``model`` for actuator pressure p_wg_kPa and speed in ``cols``."""
    return measured(model, "wg_pos", cols, actuator_position(model, cols, p_wg_kPa, fs_hz))


@dataclass
class Submodel:
    """One submodel: name, measured output column, input columns, the data, training and held-out masks."""

    name: str
    signal: str
    inputs: tuple
    data: object
    train: np.ndarray
    heldout: np.ndarray
    nominal: object = None
    """The model with the free parameters fitted, against which an effect's size is judged."""

    def residual(self, model):
        """Measured minus predicted output over the whole record (output units)."""
        return self.data[self.signal] - self.predict(model)

    def fit(self, model, names, x0, lower, upper):
        """Least-squares model fields ``names`` (bounds lower..upper) on the training split, others held; return the model."""
        def resid(x):
            """Training residual with ``names`` set to x."""
            return self.residual(model.replace(**dict(zip(names, x))))[self.train]

        x0 = np.clip(np.asarray(x0, dtype=float), np.asarray(lower) + 1e-9, np.asarray(upper) - 1e-9)
        result = least_squares(resid, x0, bounds=(lower, upper), diff_step=1e-3, max_nfev=60)
        return model.replace(**{n: float(v) for n, v in zip(names, result.x)})


class PressureModel(Submodel):
    """Actuator pressure p_wg (kPa) from duty and feeding pressures: hysteresis, map eq 2.4/2.5, delay."""

    def unsensed(self, model):
        """True p_wg (kPa) of ``model`` over the whole record, before its sensor."""
        return actuator_pressure(model, self.data)

    def predict(self, model):
        """Predicted measured p_wg (kPa) over the whole record."""
        return measured(model, "p_wg", self.data, self.unsensed(model))

    def fit_free(self, model):
        """Refit u_max (%) on the training split; return the model."""
        return self.fit(model, ("u_max",), [model.u_max], [model.u_min + model.plateau_pct + 5.0], [100.0])


class PositionModel(Submodel):
    """Wastegate position wg_pos (%) from p_wg (kPa): eq 2.1 with gain ratio and drift, dynamics eq 2.6."""

    def unsensed(self, model):
        """True wg_pos (%) of ``model`` over the whole record (from the measured p_wg), before its sensor."""
        return actuator_position(model, self.data, unmeasured(model, "p_wg", self.data), self.data.fs_hz)

    def predict(self, model):
        """Predicted measured wg_pos (%) over the whole record."""
        return measured(model, "wg_pos", self.data, self.unsensed(model))

    def fit_free(self, model):
        """Refit the opening-pressure offset dp0_kPa on the training split; return the model."""
        return self.fit(model, ("dp0_kPa",), [model.dp0_kPa], [-60.0], [60.0])


@dataclass
class BoostModel(Submodel):
    """Boost p_ic (kPa): the plant simulated on the data's wg_dc, N, throttle and ambient, then bias, lag, pulsation."""

    WARMUP_S = 2.0
    """Samples of the first seconds are left out of every fit (the simulation starts from steady state)."""

    plant: object = None

    def __post_init__(self):
        """Drop the first WARMUP_S seconds from both splits; prepare the simulation cache."""
        self.plant = self.plant or load_plant_parameters()
        early = self.data["t"] < self.data["t"][0] + self.WARMUP_S
        self.train = self.train & ~early
        self.heldout = self.heldout & ~early
        self._cache = (None, None)

    def unsensed(self, model):
        """True p_ic (kPa) of the plant running the actuator of ``model``, before its sensor."""
        return self.simulate(model)

    def simulate(self, model):
        """Sensor-free p_ic (kPa) of the plant running the actuator of ``model`` on the data's inputs."""
        overrides = actuator_overrides(model)
        key = repr(sorted(overrides.items()))
        if self._cache[0] == key:
            return self._cache[1]
        d = self.data
        sensor_free = {"sensor.p_ic_bias_kPa": 0.0, "sensor.p_ic_lag_s": 0.0, "sensor.pulsation_kPa": 0.0}
        plant = self.plant.with_overrides(dict(overrides, **sensor_free), "analysis model")
        t = d["t"] - d["t"][0]
        values = np.column_stack([d["N"], d["throttle"], d["wg_dc"], np.full(t.size, np.nan)])
        cols = simulate_open_loop(plant, Schedule(t, values, np.ones(t.size)), float(t[-1]), d.fs_hz,
                                  float(np.median(d["p_amb"])), float(np.median(d["T_amb"])))
        p = np.interp(t, cols["t"], cols["p_ic"])
        self._cache = (key, p)
        return p

    def predict(self, model):
        """Predicted measured p_ic (kPa): simulated boost plus bias, through the sensor lag, plus pulsation."""
        return measured(model, "p_ic", self.data, self.unsensed(model))

    def fit_free(self, model):
        """The boost submodel has no free parameter of its own; return ``model``."""
        return model


@dataclass
class FeedforwardModel(Submodel):
    """Feedback share of the duty u_fb = wg_dc - u_ff (%) of closed-loop data at steady state: 0 if the map were exact."""

    SETTLE_S = 2.5
    """Samples this long (s) after a change of p_ref or N are not steady."""
    TOLERANCE_KPA = 3.0
    """Largest |p_ref - p_ic| (kPa) of a steady sample."""
    DRIFT_PCT = 0.1
    """Largest change (% duty) of the 1 s mean feedback share over the last second of a steady sample."""

    def __post_init__(self):
        """Restrict both splits to steady, unsaturated samples."""
        steady = self.steady()
        self.train = self.train & steady
        self.heldout = self.heldout & steady

    def steady(self):
        """Samples settled at a constant p_ref and speed, boost on reference, duty not saturated, feedback still."""
        d = self.data
        change = np.concatenate(([True], (np.abs(np.diff(d["p_ref"])) > 0.5) | (np.abs(np.diff(d["N"])) > 20.0)))
        last_change = d["t"][np.maximum.accumulate(np.where(change, np.arange(len(d)), 0))]
        settled = d["t"] - last_change >= self.SETTLE_S
        on_ref = np.abs(d["p_ref"] - d["p_ic"]) <= self.TOLERANCE_KPA
        unsaturated = (d["wg_dc"] > 0.5) & (d["wg_dc"] < 99.5)
        back = max(1, int(round(d.fs_hz)))
        smooth = np.convolve(d["u_fb"], np.full(back, 1.0 / back), mode="same")
        drift = np.full(len(d), np.inf)
        drift[back:] = np.abs(smooth[back:] - smooth[:-back])
        return settled & on_ref & unsaturated & (drift <= self.DRIFT_PCT)

    def unsensed(self, model):
        """Predicted steady feedback share (% duty): minus the feedforward error interpolated in N."""
        if model.ff_error is None:
            return np.zeros(len(self.data))
        return -np.interp(self.data["N"], model.ff_error[0], model.ff_error[1])

    def predict(self, model):
        """Predicted steady feedback share (% duty); it has no sensor of its own."""
        return self.unsensed(model)

    def fit_free(self, model):
        """The feedforward check has no free parameter; return ``model``."""
        return model


def build(data, plant_params=None):
    """Submodels the data allow (boost on ``plant_params``; closed-loop data gain u_fb = wg_dc - u_ff, %), {name: missing}."""
    duration = float(data["t"][-1] - data["t"][0])
    if duration < 3 * BLOCK_S:
        raise DataFormatError(f"{data.source}: {duration:.3g} s of data; the analysis needs at least "
                              f"{3 * BLOCK_S:g} s (two training blocks and one held-out block of {BLOCK_S:g} s)")
    train, heldout = split(data["t"], data.valid)
    if "wg_dc" in data and "u_ff" in data:
        data.columns["u_fb"] = data["wg_dc"] - data["u_ff"]
    specs = (("pressure", PressureModel, "p_wg", ("wg_dc", "p_ac", "p_bc")),
             ("position", PositionModel, "wg_pos", ("p_wg", "N")),
             ("boost", BoostModel, "p_ic", ("wg_dc", "N", "throttle", "p_amb", "T_amb")),
             ("feedforward", FeedforwardModel, "u_fb", ("p_ref", "p_ic", "N", "wg_dc", "u_ff")))
    built, missing = {}, {}
    for name, cls, signal, needed in specs:
        absent = [c for c in (signal,) + needed if c not in data and c not in DERIVED]
        if absent:
            missing[name] = absent
        elif cls is BoostModel:
            built[name] = cls(name, signal, needed, data, train, heldout, plant=plant_params)
        else:
            built[name] = cls(name, signal, needed, data, train, heldout)
    return built, missing
