"""The plant-output paths (p_ic, p_im, m_air, w_tc, p_ac, p_bc): the plant on the logged inputs, then the sensor."""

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
"""Duty-noise simulations: put back every NOISE_SPACING_S (s) on NOISE_IMPULSES samples, at most
NOISE_SIMULATIONS and NOISE_BUDGET_S (s) simulated, at least one.
"""
MIN_DUTY_NOISE_PCT = 0.05
"""Logged duty noise (% duty) below which its share is not simulated: half the step of a duty logged to 0.1 %."""

@dataclass
class BoostModel(Submodel):
    """A plant output (kPa, kg/s, rad/s): the plant with the extended actuator on the logged inputs, then the sensor."""

    WARMUP_S = 2.0
    """Samples of the first seconds of every record are left out (the simulation starts from steady state)."""

    plant: object = None
    cache: dict = None
    """Simulations shared by the submodels of one dataset: {model key: {output: series}}, the CACHED latest."""
    CACHED = 4
    """Simulations kept: nominal, extended and candidates between (an hour at 80 Hz: 9 MB each)."""
    resolution: dict = None
    """Input resolutions shared by the submodels of one dataset: {output: signal units}."""
    duty_noise: dict = None
    """The duty noise's responses shared by the submodels of one dataset (duty_noise_responses)."""

    def __post_init__(self):
        """Masks less WARMUP_S per record; the plant; the shared caches."""
        super().__post_init__()
        self.plant = self.plant or load_plant_parameters()
        self.cache = {} if self.cache is None else self.cache
        self.resolution = {} if self.resolution is None else self.resolution
        self.duty_noise = {} if self.duty_noise is None else self.duty_noise

    def restriction(self):
        """All but the first WARMUP_S (s) of each record."""
        return super().restriction() & (self.data.since_record_start() >= self.WARMUP_S)

    def unsensed(self, model):
        """The true output with ``model``'s actuator, before the sensor."""
        return self.simulate(model)[self.signal]

    def simulate(self, model):
        """Sensor-free outputs {name: series} with ``model``'s actuator."""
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
        """Start simulate(model) in a thread; its next call takes the result."""
        overrides = actuator_overrides(model)
        key = repr(sorted(overrides.items()))
        if key in self.cache:
            return
        future = Future()

        def run():
            """Set the simulation's outcome on the future."""
            try:
                future.set_result(self.run_plant(overrides, ramped=True))
            except BaseException as error:  # handed to the caller of simulate
                future.set_exception(error)

        threading.Thread(target=run, name="plant simulation", daemon=True).start()
        self.keep(key, future)

    def keep(self, key, outputs):
        """Cache ``outputs`` under ``key``, keeping CACHED."""
        while len(self.cache) >= self.CACHED:
            del self.cache[next(iter(self.cache))]
        self.cache[key] = outputs

    def run_plant(self, overrides, ramped, parts=None, duty_pct=None):
        """Sensor-free outputs with actuator ``overrides`` (see replay.plant_on_record)."""
        sensor_free = {"sensor.p_ic_bias_kPa": 0.0, "sensor.p_ic_lag_s": 0.0, "sensor.pulsation_kPa": 0.0}
        plant = self.plant.with_overrides(dict(overrides, **sensor_free), "analysis model")
        return plant_on_record(plant, self.data, PLANT_OUTPUTS, duty_pct, ramped, parts)

    def input_resolution(self):
        """Mean change (signal units) of the output with inputs held, not ramped: an offset sparse logs explain."""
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
        """The simulated output through its sensor."""
        return measured(model, self.signal, self.data, self.unsensed(model))

    def input_noise(self, model):
        """Expected squared error per sample (signal units^2) the logged duty's noise adds: a slow log holds it."""
        responses, spacing = self.duty_noise_responses()
        if not responses:
            return None
        sensor = model.sensor(self.signal)
        total = sum(sensor_lag(self.data["t"], r[self.signal], sensor.lag_s) ** 2 for r in responses)
        return sensor.gain * sensor.gain * spacing / len(responses) * centred_mean(total, spacing)

    def duty_noise_responses(self):
        """([{output: change}], spacing): answers to ±1 std duty noise on combs NOISE_SPACING_S apart (squares add)."""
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
        """None of its own."""
        return (), [], [], []


def kicked_duty(duty_pct, kick_pct):
    """Duty (%) plus kicks (%), a kick leaving 0..100 % reversed, then clipped."""
    kicked = duty_pct + kick_pct
    outside = (kicked < 0.0) | (kicked > 100.0)
    kicked[outside] = duty_pct[outside] - kick_pct[outside]
    return np.clip(kicked, 0.0, 100.0)
