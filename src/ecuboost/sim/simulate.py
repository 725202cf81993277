"""Compiled fixed-step plant simulation, open loop (scheduled duty) or closed loop (tick every Ts).

A row at t: its step's inputs and p_wg, interpolated states, pulsation at t (aliasing, thesis 2.2.1), noise.
"""

import copy
import math

import numpy as np


from ecuboost.controller import OUT_D, OUT_FAULT, OUT_FF_LEARN, OUT_I, OUT_P, OUT_U_FF, check_learned, learned_view
from ecuboost.controller import new_outputs as new_ctrl_outputs
from ecuboost.controller import new_state as new_ctrl_state
from ecuboost.controller import pack, tick
from ecuboost.numeric.compiled import kernel, released_kernel
from ecuboost.controller.layout import P_TS
from ecuboost.budget import check_memory, check_steps
from ecuboost.errors import ScenarioError, shown
from ecuboost.plant.conditions import Conditions
from ecuboost.plant.engine import new_outputs, new_state, outputs_finite, plant_step, pulsation
from ecuboost.plant.stepper import diverged
from ecuboost.plant.layout import O_LEN, O_P_IC, O_P_SENS, O_P_WG, OUTPUT_NAMES, S_DT, S_PHASE, S_TIME
from ecuboost.sim.schedule import IN_N, IN_P_REF, IN_THROTTLE, IN_WG_DC, INPUT_NAMES, advance_knot, input_at
from ecuboost.numeric.sensors import PULSATION_HZ_PER_RPM

R_T = 0
R_IN = 1                       # the IN_LEN inputs follow
R_P_AMB = R_IN + len(INPUT_NAMES)
R_T_AMB = R_P_AMB + 1
R_OUT = R_T_AMB + 1            # the O_LEN plant outputs follow
R_CTRL = R_OUT + O_LEN         # controller terms u_ff, P, I, D, fault, ff_learn
ROW_LEN = R_CTRL + 6
CONTROL_NAMES = ("u_ff", "P", "I", "D", "fault", "ff_learn")
ROW_NAMES = ("t",) + INPUT_NAMES + ("p_amb", "T_amb") + OUTPUT_NAMES + CONTROL_NAMES
"""Column name per row index."""


@kernel
def _record(rows, k, t_k, w, prev, out, state, params, N, th, duty, r, p_amb, T_amb, cout, noise):
    """Row k at t_k (s), weight w between ``prev`` and ``out``: inputs, outputs, pulsation, noise."""
    rows[k, R_T] = t_k
    rows[k, R_IN + IN_N] = N
    rows[k, R_IN + IN_THROTTLE] = th
    rows[k, R_IN + IN_WG_DC] = duty
    rows[k, R_IN + IN_P_REF] = r
    rows[k, R_P_AMB] = p_amb
    rows[k, R_T_AMB] = T_amb
    for j in range(O_LEN):
        rows[k, R_OUT + j] = prev[j] + w * (out[j] - prev[j])
    rows[k, R_OUT + O_P_WG] = out[O_P_WG]
    lag_back = (1.0 - w) * state[S_DT]
    phase = state[S_PHASE] - 2.0 * math.pi * PULSATION_HZ_PER_RPM * N * lag_back
    rows[k, R_OUT + O_P_IC] = rows[k, R_OUT + O_P_SENS] + pulsation(params, state, N, phase)
    rows[k, R_CTRL] = cout[OUT_U_FF]
    rows[k, R_CTRL + 1] = cout[OUT_P]
    rows[k, R_CTRL + 2] = cout[OUT_I]
    rows[k, R_CTRL + 3] = cout[OUT_D]
    rows[k, R_CTRL + 4] = cout[OUT_FAULT]
    rows[k, R_CTRL + 5] = cout[OUT_FF_LEARN]
    for j in range(ROW_LEN):
        if noise[j] > 0.0:
            rows[k, j] += noise[j] * np.random.normal()


@released_kernel  # the analysis simulates the nominal plant in a second thread
def run_loop(params, state, out, t_knots, values, ramp, n_steps, row_dt, rows, noise, seed,
             closed, cparams, cstate, cout, p_amb_kPa, T_amb_K):
    """n_steps plant steps (closed != 0: with the tick), rows every row_dt: first non-finite step (stops) or -1."""
    return run_steps(params, state, out, out.copy(), t_knots, values, ramp, n_steps, row_dt, rows, noise, seed,
                     closed, cparams, cstate, cout, p_amb_kPa, T_amb_K)


@kernel
def run_steps(params, state, out, prev, t_knots, values, ramp, n_steps, row_dt, rows, noise, seed,
              closed, cparams, cstate, cout, p_amb_kPa, T_amb_K):
    """run_loop without allocation; ``prev`` (O_LEN): outputs before a recorded row's step."""
    if seed >= 0:
        np.random.seed(seed)
    dt = state[S_DT]
    k_knot = 0
    k_row = 0
    n_rows = rows.shape[0]
    n_tick = 0
    Ts = cparams[P_TS] if closed else 1.0
    duty = values[0, IN_WG_DC]
    r = np.nan
    for i in range(n_steps):
        t = i * dt
        k_knot = advance_knot(t_knots, k_knot, t)
        N = input_at(t_knots, values, ramp, k_knot, t, IN_N)
        th = input_at(t_knots, values, ramp, k_knot, t, IN_THROTTLE)
        if closed:
            r = input_at(t_knots, values, ramp, k_knot, t, IN_P_REF)
            if t >= n_tick * Ts - 1e-9:
                y = out[O_P_IC]
                if noise[R_OUT + O_P_IC] > 0.0:
                    y += noise[R_OUT + O_P_IC] * np.random.normal()
                duty = tick(cparams, cstate, cout, r, y, N)
                n_tick += 1
        else:
            duty = input_at(t_knots, values, ramp, k_knot, t, IN_WG_DC)
        t_new = (i + 1) * dt
        if k_row < n_rows and k_row * row_dt < t_new - 1e-9:
            for j in range(O_LEN):
                prev[j] = out[j]
        plant_step(params, state, out, duty, th, N, p_amb_kPa, T_amb_K)
        if not outputs_finite(out):
            return i
        while k_row < n_rows and k_row * row_dt < t_new - 1e-9:
            t_k = k_row * row_dt
            _record(rows, k_row, t_k, max((t_k - t) / dt, 0.0), prev, out, state, params, N, th, duty, r,
                    p_amb_kPa, T_amb_K, cout, noise)
            k_row += 1
    while k_row < n_rows and k_row * row_dt <= n_steps * dt + 1e-9:  # rows at the end of the last step
        _record(rows, k_row, k_row * row_dt, 1.0, out, out, state, params, N, th, duty, r, p_amb_kPa, T_amb_K,
                cout, noise)
        k_row += 1
    return -1


def _noise_vector(noise):
    """Noise std per row column from {schema name: std}."""
    vec = np.zeros(ROW_LEN)
    for name, std in (noise or {}).items():
        if name not in ROW_NAMES or name == "t" or not (math.isfinite(std) and std >= 0.0):
            raise ScenarioError(f"simulation: noise {name} = {shown(std)}: needs a signal column and a std >= 0")
        vec[ROW_NAMES.index(name)] = std
    return vec


def _columns(rows, closed, outputs=None):
    """{schema name: column copy} (open loop: no p_ref or terms; only ``outputs`` if given)."""
    names = ROW_NAMES if closed else tuple(n for n in ROW_NAMES if n not in ("p_ref",) + CONTROL_NAMES)
    if outputs is not None:
        names = tuple(n for n in names if n in outputs)
    return {name: np.ascontiguousarray(rows[:, ROW_NAMES.index(name)]) for name in names}


class Loop:
    """The compiled loop's plant and controller arrays; each :meth:`run` continues where the last ended."""

    def __init__(self, params, calibration=None, conditions=Conditions(), learned=None):
        """Plant at rest in ``conditions`` (no warm-up); controller from ``calibration``, ``learned`` (%)."""
        self.params, self.p_amb_kPa, self.T_amb_K = params, float(conditions.p_amb_kPa), float(conditions.T_amb_K)
        self.state = new_state(params, conditions.dt_s, self.p_amb_kPa, self.T_amb_K)
        self.out = new_outputs()
        self.calibration = calibration
        self.closed = calibration is not None
        self.cparams = pack(calibration) if self.closed else np.zeros(1)
        self.cstate = new_ctrl_state(self.cparams) if self.closed else np.zeros(1)
        self.cout = new_ctrl_outputs()
        if learned is not None:
            self.learned[...] = check_learned(calibration, learned)

    @property
    def learned(self):
        """Learned feedforward correction (%), a view of the state."""
        return learned_view(self.calibration, self.cstate)

    @property
    def dt_s(self):
        """Plant step (s)."""
        return float(self.state[S_DT])

    @property
    def p_ic_kPa(self):
        """Boost pressure measured after the last step (kPa)."""
        return float(self.out[O_P_IC])

    def copy(self) -> "Loop":
        """Independent copy in the same state."""
        twin = copy.copy(self)
        for name in ("state", "out", "cparams", "cstate", "cout"):
            setattr(twin, name, getattr(self, name).copy())
        return twin

    def steps_for(self, duration_s):
        """Whole plant steps covering ``duration_s``, at least one."""
        return max(int(math.ceil(duration_s / self.dt_s - 1e-9)), 1)

    def run(self, schedule, n_steps, rows=None, row_dt_s=1.0, *, noise=None, seed=-1, closed=None, where="simulation"):
        """Advance ``n_steps`` on ``schedule`` (s from this run's start), rows every ``row_dt_s``.

        ``noise``: ROW_LEN std (seed -1: as is).
        """
        bad = run_loop(self.params.array, self.state, self.out, schedule.t, schedule.values, schedule.ramp, n_steps,
                 row_dt_s, np.zeros((0, ROW_LEN)) if rows is None else rows,
                 np.zeros(ROW_LEN) if noise is None else noise, seed, self.closed if closed is None else closed,
                 self.cparams, self.cstate, self.cout, self.p_amb_kPa, self.T_amb_K)
        if bad >= 0:
            raise diverged(self.out, self.state[S_TIME], where)

    def record(self, schedule, duration_s, rate_Hz, *, noise=None, seed=-1, closed=None):
        """Rows every 1/rate_Hz s over ``duration_s`` of ``schedule``."""
        rows = np.full((int(math.floor(duration_s * rate_Hz + 1e-9)) + 1, ROW_LEN), np.nan)
        self.run(schedule, self.steps_for(duration_s), rows, 1.0 / rate_Hz, noise=noise, seed=seed, closed=closed)
        return rows


def check_budget(duration_s, sample_rate_Hz, conditions, where="simulation") -> None:
    """BudgetExceeded (naming ``where``) if rows or plant steps exceed ecuboost.budget."""
    n_rows = math.floor(duration_s * sample_rate_Hz + 1e-9) + 1
    check_memory(2 * n_rows * ROW_LEN * 8, f"{n_rows:.4g} rows ({duration_s:g} s at {sample_rate_Hz:g} Hz)", where)
    dt_s, warmup_s = conditions.dt_s, conditions.warmup_s
    check_steps((warmup_s + duration_s) / dt_s, f"{warmup_s:g} s of warm-up and {duration_s:g} s at dt = {dt_s:g} s",
                where)


def _check_settings(duration_s, sample_rate_Hz, conditions) -> None:
    """ScenarioError unless duration, rate, dt are finite and > 0 and warm-up >= 0 (s)."""
    c = conditions
    for name, value in (("duration", duration_s), ("sample_rate", sample_rate_Hz), ("dt", c.dt_s),
                        ("warmup", c.warmup_s)):
        if not (math.isfinite(value) and (value > 0.0 or (name == "warmup" and value == 0.0))):
            raise ScenarioError(f"simulation: {name} = {shown(value)} must be a finite number > 0")
    check_budget(duration_s, sample_rate_Hz, c)


def _simulate(params, schedule, duration_s, *, sample_rate_Hz, conditions, noise, seed, controller, learned=None,
              outputs=None):
    """Warm up at the t = 0 inputs, then run: the columns; ``learned`` (%) overwritten."""
    closed = controller is not None
    schedule.check(("N", "throttle", "p_ref") if closed else ("N", "throttle", "wg_dc"))
    _check_settings(duration_s, sample_rate_Hz, conditions)
    loop = Loop(params, controller, conditions, learned)
    warmup_s, dt_s = conditions.warmup_s, conditions.dt_s
    loop.run(schedule.first(), max(int(round(warmup_s / dt_s)), 1), where=f"simulation, {warmup_s:g} s warm-up")
    loop.state[S_TIME] = 0.0
    rows = loop.record(schedule, duration_s, sample_rate_Hz, noise=_noise_vector(noise), seed=seed)
    if learned is not None:
        learned[...] = loop.learned
    return _columns(rows, closed, outputs)


def simulate_open_loop(params, schedule, duration_s, *, sample_rate_Hz=80.0, conditions=Conditions(), noise=None,
                       seed=0, outputs=None):
    """Plant with duty from ``schedule``: {schema name: column} at sample_rate_Hz."""
    return _simulate(params, schedule, duration_s, sample_rate_Hz=sample_rate_Hz, conditions=conditions, noise=noise,
                     seed=seed, controller=None, outputs=outputs)


def simulate_closed_loop(params, calibration, schedule, duration_s, *, sample_rate_Hz=80.0, conditions=Conditions(),
                         noise=None, seed=0, learned=None):
    """Closed loop on p_ref from ``schedule``: columns with terms; ``learned`` (%) in, final out."""
    return _simulate(params, schedule, duration_s, sample_rate_Hz=sample_rate_Hz, conditions=conditions, noise=noise,
                     seed=seed, controller=calibration, learned=learned)


def simulate_scenario(scenario, params, calibration=None, learned=None):
    """A loaded Scenario on ``params`` (closed loop: ``calibration``, ``learned``): the columns."""
    if scenario.pulsation_kPa is not None:
        params = params.with_overrides({"sensor.pulsation_kPa": scenario.pulsation_kPa}, scenario.source)
    check_budget(scenario.duration_s, scenario.sample_rate_Hz, scenario.conditions, scenario.source)
    options = {"sample_rate_Hz": scenario.sample_rate_Hz, "conditions": scenario.conditions, "noise": scenario.noise,
               "seed": scenario.seed}
    if scenario.mode == "closed_loop":
        if calibration is None:
            raise ScenarioError(f"{scenario.source}: mode closed_loop needs a calibration")
        return simulate_closed_loop(params, calibration, scenario.schedule, scenario.duration_s, learned=learned,
                                    **options)
    return simulate_open_loop(params, scenario.schedule, scenario.duration_s, **options)
