"""Benchmark of the compiled plant simulator; prints JSON. Times are CPU seconds of this process (one core),
best of several repeats, so that other load on the machine counts as little as possible.

1. Closed loop (plant + controller tick, 1 ms plant step): simulated seconds per CPU second.
2. The same plant as a right-hand side for scipy.integrate.solve_ivp (LSODA, integrated tick by tick with the
   duty held, the 0.1 s actuator delay kept as a tick history), same start state and controller: speed ratio and
   the largest p_ic difference between the two runs.
3. One hour of 80 Hz open-loop data: CPU time, against the same plant stepped from a Python loop (extrapolated).
"""

import argparse
import json
import time

import numpy as np
from numba import njit
from scipy.integrate import solve_ivp

from ecuboost.calibration import load_calibration
from ecuboost.controller import Controller, pack
from ecuboost.controller import new_outputs as new_ctrl_outputs
from ecuboost.controller import new_state as new_ctrl_state
from ecuboost.plant import Conditions, Plant, load_plant_parameters
from ecuboost.sim import Schedule, simulate_open_loop
from ecuboost.numeric import actuator_pressure
from ecuboost.numeric.actuator import position_from_pressure
from ecuboost.numeric.tables import interp_clamped
from ecuboost.plant.engine import exhaust_flows, intake_flows, shaft_acceleration, turbine_power
from ecuboost.plant.layout import S_P_AC, S_P_BC, S_P_EM, S_P_IC, S_P_IM, S_W_TC, S_X1, S_X2
from ecuboost.plant.parameters import (
    P_ALPHA, P_DELAY, P_DYN_LEN, P_DYN_OFF, P_PLATEAU, P_POS_LEN, P_POS_OFF, P_QUAD_UMAX, P_QUAD_UMIN, P_SHAPE, P_TOL,
)
from ecuboost.sim.simulate import ROW_LEN, ROW_NAMES, run_loop

N_RPM, R0, R1, T_STEP = 3500.0, 150.0, 170.0, 1.0
REPEATS = 5


@njit(cache=True)
def rhs(params, x, guess, p_wg_kPa, throttle_pct, N_rpm, p_amb_kPa, T_amb_K, T_s, beta, k, p0):
    """Time derivative of [p_ic, p_im, p_em, w_tc, x1, x2] with p_ac, p_bc solved to tolerance (guess updated)."""
    p_ic, p_im, p_em, w, x1, x2 = x[0], x[1], x[2], x[3], x[4], x[5]
    wg_pos = min(max(beta * x1 + (1.0 - beta) * x2, 0.0), 100.0)
    for _ in range(50):
        m_c, P_c, p_ac, p_bc, T_ac, m_th, g_ic, g_im, m_cyl, a_ic, a_im = intake_flows(
            params, p_ic, p_im, w, guess[0], guess[1], throttle_pct, N_rpm, p_amb_kPa, T_amb_K)
        done = abs(p_ac - guess[0]) < params[P_TOL] and abs(p_bc - guess[1]) < params[P_TOL]
        guess[0], guess[1] = p_ac, p_bc
        if done:
            break
    m_exh, m_out, g_em, a_em, T_em, x_t, share_t = exhaust_flows(params, p_em, wg_pos, m_cyl, p_amb_kPa)
    P_t = turbine_power(params, m_out * share_t, T_em, x_t, w)
    dx = np.empty(6)
    dx[0] = a_ic * (m_c - m_th)
    dx[1] = a_im * (m_th - m_cyl)
    dx[2] = a_em * (m_exh - m_out)
    dx[3] = shaft_acceleration(params, w, P_t, P_c)
    x_static = position_from_pressure(p_wg_kPa, k, p0)
    dx[4] = (x_static - x1) / T_s
    dx[5] = (x1 - x2) / T_s
    return dx


def speed_tables(params, N_rpm):
    """Return (T s, beta, k %/kPa, p0 kPa) of eq. 2.6 and 2.1 at N (rpm)."""
    a = params.array
    do, dn = int(a[P_DYN_OFF]), int(a[P_DYN_LEN])
    po, pn = int(a[P_POS_OFF]), int(a[P_POS_LEN])
    return (interp_clamped(N_rpm, a[do:do + dn], a[do + dn:do + 2 * dn]),
            interp_clamped(N_rpm, a[do:do + dn], a[do + 2 * dn:do + 3 * dn]),
            interp_clamped(N_rpm, a[po:po + pn], a[po + pn:po + 2 * pn]),
            interp_clamped(N_rpm, a[po:po + pn], a[po + 2 * pn:po + 3 * pn]))


def solve_ivp_closed_loop(params, cal, plant, duration_s):
    """Run plant (solve_ivp, tick by tick) + controller from the plant's state; return tick times and p_ic (kPa)."""
    a = params.array
    s = plant.state
    x = np.array([s[S_P_IC], s[S_P_IM], s[S_P_EM], s[S_W_TC], s[S_X1], s[S_X2]])
    guess = np.array([s[S_P_AC], s[S_P_BC]])
    T_s, beta, k, p0 = speed_tables(params, N_RPM)
    ctrl = Controller(cal)
    n_delay = int(round(a[P_DELAY] / cal.Ts))
    history = [plant.outputs()["p_wg"]] * n_delay
    times, p_ic = [], []
    for i in range(int(round(duration_s / cal.Ts))):
        t = i * cal.Ts
        r = R0 if t < T_STEP else R1
        duty = ctrl.step(r, x[0], N_RPM)
        times.append(t)
        p_ic.append(x[0])
        history.append(actuator_pressure(int(a[P_SHAPE]), duty, guess[0], guess[1], a[P_QUAD_UMIN], a[P_QUAD_UMAX],
                                         a[P_ALPHA], a[P_PLATEAU]))
        p_wg = history.pop(0)
        sol = solve_ivp(lambda _t, y: rhs(a, y, guess, p_wg, 100.0, N_RPM, plant.p_amb_kPa, plant.T_amb_K,
                                          T_s, beta, k, p0),
                        (t, t + cal.Ts), x, method="LSODA", rtol=1e-5, atol=1e-4)
        x = sol.y[:, -1]
    return np.array(times), np.array(p_ic)


def compiled_closed_loop(params, cal, plant, duration_s, sample_rate_Hz):
    """Run the compiled closed loop from a copy of the plant's state; return (rows, CPU seconds)."""
    state, out = plant.state.copy(), plant.out.copy()
    cparams = pack(cal)
    cstate, cout = new_ctrl_state(cparams), new_ctrl_outputs()
    sch = Schedule(np.array([0.0, T_STEP]), np.array([[N_RPM, 100.0, np.nan, R0], [N_RPM, 100.0, np.nan, R1]]),
                   np.zeros(2))
    rows = np.full((int(duration_s * sample_rate_Hz) + 1, ROW_LEN), np.nan)
    n_steps = int(round(duration_s / plant.dt_s))
    start = time.process_time()
    run_loop(params.array, state, out, sch.t, sch.values, sch.ramp, n_steps, 1.0 / sample_rate_Hz, rows,
             np.zeros(ROW_LEN), -1, True, cparams, cstate, cout, plant.p_amb_kPa, plant.T_amb_K)
    return rows, time.process_time() - start


def main():
    """Time the three cases and print one JSON object."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="short runs: a check that the benchmark runs")
    quick = parser.parse_args().quick
    sim_s, ivp_s, hour_s, n_py = (2.0, 0.3, 60.0, 2000) if quick else (120.0, 3.0, 3600.0, 20000)
    params = load_plant_parameters()
    base = load_calibration()
    zero_map = [[0.0] * len(base.ff_p_ref)] * len(base.ff_N)
    cal = base.updated({"pid": {"Kp": 0.2, "Ki": 0.6, "Kd": 0.03}, "feedforward": {"duty": zero_map}})
    plant = Plant(params)
    plant.advance(10.0, 40.0, 100.0, N_RPM)
    compiled_closed_loop(params, cal, plant, 1.0, 1.0)                    # compile outside the timing

    cpus = sorted(compiled_closed_loop(params, cal, plant, sim_s, 1.0)[1] for _ in range(REPEATS))
    cpu = cpus[0]
    closed = {"dt_s": plant.dt_s, "controller_Ts_s": cal.Ts, "simulated_s": sim_s, "repeats": REPEATS,
              "cpu_s_best": round(cpu, 4), "cpu_s_median": round(cpus[REPEATS // 2], 4),
              "x_real_time": round(sim_s / cpu, 1), "x_real_time_median": round(sim_s / cpus[REPEATS // 2], 1),
              "target_x_real_time": 2000}

    rhs(params.array, np.array([150.0, 149.0, 160.0, 12000.0, 10.0, 10.0]), np.array([152.0, 100.0]), 120.0,
        100.0, N_RPM, 101.3, 298.0, 0.15, 2.0, 0.8, 110.0)
    cpu_ivp = np.inf
    for _ in range(3):
        start = time.process_time()
        t_ivp, p_ivp = solve_ivp_closed_loop(params, cal, plant, ivp_s)
        cpu_ivp = min(cpu_ivp, time.process_time() - start)
    rows, _ = compiled_closed_loop(params, cal, plant, ivp_s, 1.0 / cal.Ts)
    p_c = rows[: len(t_ivp), ROW_NAMES.index("p_ic_true")]
    ivp = {"method": "LSODA", "rtol": 1e-5, "atol": 1e-4, "simulated_s": ivp_s, "cpu_s_best_of_3": round(cpu_ivp, 3),
           "x_real_time": round(ivp_s / cpu_ivp, 2),
           "compiled_speedup": round((sim_s / cpu) / (ivp_s / cpu_ivp), 1),
           "target_speedup": 50,
           "max_abs_p_ic_difference_kPa": round(float(np.max(np.abs(p_c - p_ivp))), 3)}

    hour = Schedule(np.array([0.0, 600.0, 1800.0, 3600.0]),
                    np.array([[3000.0, 100.0, 30.0, np.nan], [4000.0, 100.0, 50.0, np.nan],
                              [2500.0, 100.0, 10.0, np.nan], [5000.0, 100.0, 80.0, np.nan]]), np.array([0, 1, 1, 1.0]))
    start = time.process_time()
    cols = simulate_open_loop(params, hour, hour_s, sample_rate_Hz=80.0, conditions=Conditions(warmup_s=5.0))
    cpu_hour = time.process_time() - start
    py = Plant(params)
    start = time.process_time()
    for _ in range(n_py):
        py.step(40.0, 100.0, 3000.0)
    per_step = (time.process_time() - start) / n_py
    python_hour = per_step * hour_s / py.dt_s
    hour_case = {"rows": len(cols["t"]), "sample_rate_Hz": 80.0, "cpu_s": round(cpu_hour, 3),
                 "x_real_time": round(hour_s / cpu_hour, 1),
                 "python_stepped_cpu_s_estimate": round(python_hour, 1),
                 "speedup_vs_python_stepped": round(python_hour / cpu_hour, 1)}
    print(json.dumps({"closed_loop_1ms": closed, "solve_ivp_same_rhs": ivp, "open_loop_hour_80Hz": hour_case},
                     indent=2))


if __name__ == "__main__":
    main()
