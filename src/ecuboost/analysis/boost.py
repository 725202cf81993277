"""The plant-output paths: p_ic, p_im, m_air, w_tc (and the feeding pressures p_ac, p_bc where logged) simulated by
the plant on the record's own logged inputs with the actuator as extended, then the signal's sensor terms; the
share of their error the logged duty's noise adds."""

import threading
from concurrent.futures import Future
from dataclasses import dataclass, replace

import numpy as np

from ecuboost.analysis.model import actuator_overrides
from ecuboost.analysis.noise import moving_samples
from ecuboost.analysis.replay import plant_on_record
from ecuboost.analysis.sensing import centred_mean, measured, sensor_lag
from ecuboost.analysis.submodel import Submodel
from ecuboost.plant import load_plant_parameters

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
                                         duty_pct=kicked_duty(d["wg_dc"], sigma * signs * hit))
                    responses.append({name: np.nan_to_num(out[name] - base[name]) for name in PLANT_OUTPUTS})
            self.duty_noise.update(responses=responses, spacing=spacing)
        return self.duty_noise["responses"], self.duty_noise["spacing"]

    def free_parameters(self, model):
        """The plant outputs have no free parameter of their own."""
        return (), [], [], []


def kicked_duty(duty_pct, kick_pct):
    """Duty (%) with kicks (%) added, each kick that would leave 0..100 % turned the other way (then clipped)."""
    kicked = duty_pct + kick_pct
    outside = (kicked < 0.0) | (kicked > 100.0)
    kicked[outside] = duty_pct[outside] - kick_pct[outside]
    return np.clip(kicked, 0.0, 100.0)
