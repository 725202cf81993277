"""Sensor effects on a measured signal: sensor_bias and sensor_lag (the plant's knobs for p_ic)."""

import numpy as np
from scipy.optimize import least_squares

from ecuboost.analysis.effects import Effect, Finding, grid_sse, refine_minimum, register, training_sse
from ecuboost.analysis.sensing import measured, sensor_lag

MAX_LAG_S = 0.6
MIN_LAG_SAMPLES = 2.0
"""Smallest lag (sample intervals) that counts: a shorter one changes about one sample after each step of the input,
as much as where the step fell within its sample interval does (the log does not say)."""
MIN_BIAS = 0.3
"""Smallest offset (signal units) that counts, beyond what the reconstruction of sparse inputs can produce."""
PLANT_KNOBS = {"sensor_bias": ("sensor.p_ic_bias_kPa", "bias"), "sensor_lag": ("sensor.p_ic_lag_s", "lag_s")}
"""Plant-file key and reported parameter of each sensor effect on p_ic (the plant has sensor knobs only there)."""


class SensorEffect(Effect):
    """An effect of one signal's sensor (a plant knob on p_ic only)."""

    signals = ("p_ic", "p_wg", "wg_pos", "p_im", "p_ac", "p_bc")

    def applies(self, sub):
        """Tried on the submodel's own output."""
        return sub.signal in self.signals

    def knob(self, signal):
        """Plant-file key and reported parameter on p_ic, else None."""
        return PLANT_KNOBS[self.name] if signal == "p_ic" else None

    def change(self, model, parameters, cols):
        """Model whose sensor parameters["sensor"] (default p_ic) has the parameter."""
        _, reported = PLANT_KNOBS[self.name]
        return model.with_sensor(parameters.get("sensor", "p_ic"), **{reported: parameters[reported]})


@register
class SensorBias(SensorEffect):
    """Constant offset (signal units) of the sensor."""

    name = "sensor_bias"
    needs_motion = False

    @staticmethod
    def offset(sub, model):
        """Least-squares offset (signal units) of the unbiased training residual through the lag."""
        d = sub.data
        unbiased = sub.predict(model.with_sensor(sub.signal, bias=0.0))
        unit = sensor_lag(d["t"], np.ones(len(d)), model.sensor(sub.signal).lag_s)
        r, u = (d[sub.signal] - unbiased)[sub.train], unit[sub.train]
        return float(np.sum(r * u) / np.sum(u * u))

    def estimate(self, sub, model):
        """Least-squares offset, refitted with the free parameters."""
        bias = self.offset(sub, model)
        names, x0, lower, upper = sub.free_parameters(model)
        after = model.with_sensor(sub.signal, bias=bias)
        if names:
            def trial(x):
                """``model`` with offset x[0] and the free parameters x[1:]."""
                return model.with_sensor(sub.signal, bias=float(x[0])).replace(**dict(zip(names, map(float, x[1:]))))

            start = np.clip([bias] + list(x0), [-np.inf] + list(lower), [np.inf] + list(upper))
            fit = least_squares(lambda x: sub.residual(trial(x))[sub.train], start, diff_step=1e-3, max_nfev=80,
                                bounds=([-np.inf] + list(lower), [np.inf] + list(upper)))
            after = trial(fit.x)
            bias = after.sensor(sub.signal).bias
        nominal = sub.nominal.sensor(sub.signal).bias
        evidence = {"nominal_bias": nominal}
        large = abs(bias - nominal) >= MIN_BIAS
        if large:  # the resolution costs a simulation: only asked for when it can decide
            evidence["input_resolution"] = sub.input_resolution()
            large = abs(bias - nominal) >= MIN_BIAS + evidence["input_resolution"]
        return Finding(self.name, sub.signal, {"bias": bias}, after, evidence, large)


@register
class SensorLag(SensorEffect):
    """First-order lag (time constant lag_s, s) of the sensor."""

    name = "sensor_lag"

    def estimate(self, sub, model):
        """Time constant (s) of least net training sse on a 0.01 s grid, refined by a parabola."""
        d = sub.data
        raw = sub.unsensed(model)
        grid = np.arange(0.0, MAX_LAG_S + 1e-9, 0.01)

        def error(tau):
            """Net training sse with the sensor lag tau (s)."""
            lagged = model.with_sensor(sub.signal, lag_s=tau)
            return sub.net_sse(lagged, training_sse(sub, measured(lagged, sub.signal, d, raw)), sub.train)

        sse = grid_sse(error, grid)
        tau = max(0.0, refine_minimum(grid, sse))
        after = sub.fit_free(model.with_sensor(sub.signal, lag_s=tau))
        nominal = sub.nominal.sensor(sub.signal).lag_s
        large = abs(tau - nominal) >= max(MIN_LAG_SAMPLES / d.fs_hz, 0.01)
        return Finding(self.name, sub.signal, {"lag_s": tau}, after, {"nominal_lag_s": nominal}, large)
