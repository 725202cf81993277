"""Each term of the compiled tick against hand-worked values (thesis ch. 3 and 4.2.1)."""

import os
import subprocess
import sys

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import RegularGridInterpolator

from ecuboost.controller import (
    OUT_D, OUT_I, OUT_KP, OUT_P, OUT_SAT, OUT_U, OUT_U_FF, Controller, new_outputs, new_state, pack, tick,
)

from ecuboost.calibration import write_calibration

from calibrations import controller_calibration

# Flat feedforward of 30 %, Kp0 = 2 %/kPa, Ki = 5 %/(kPa s), Kd = 0.1 % s/kPa, Tf = 0.04 s, Ts = 0.01 s.
HAND = {
    "Ts": 0.01,
    "pid": {"Kp": 2.0, "Ki": 5.0, "Kd": 0.1, "Tf": 0.04, "beta_d": 0.0, "u_lo": 0.0, "u_hi": 100.0},
    "gain_schedule": {"e1": 5.0, "e2": 15.0, "kp_beta": 1.0},
    "feedforward": {"p_ref": [100.0, 200.0], "N": [1000.0, 7000.0], "duty": [[30.0, 30.0], [30.0, 30.0]]},
}


def controller(changes=None):
    """Return a Controller of the test calibration with HAND and ``changes`` merged in."""
    cal = controller_calibration().updated(HAND).updated(changes or {})
    return Controller(cal)


def test_tick_is_the_compiled_function_and_runs_inside_other_compiled_code():
    assert isinstance(tick, numba.core.registry.CPUDispatcher)

    @numba.njit
    def run(params, state, out, y):
        total = 0.0
        for k in range(y.size):
            total += tick(params, state, out, 150.0, y[k], 3000.0)
        return total

    ctl = controller()
    total = run(ctl.params, new_state(ctl.params), new_outputs(), np.array([140.0, 142.0, 143.0]))
    assert total == pytest.approx(50.5 + 42.9 + 40.05, rel=1e-12)
    assert tick.nopython_signatures


ALLOCATION_PROBE = """
import sys
import numba, numpy as np
from ecuboost.calibration import load_calibration
from ecuboost.controller import Controller, tick

@numba.njit
def run(params, state, out, y):
    for k in range(y.size):
        tick(params, state, out, 150.0, y[k], 3000.0)

def allocations(action):
    before = numba.core.runtime.rtsys.get_allocation_stats()
    action()
    after = numba.core.runtime.rtsys.get_allocation_stats()
    return after.alloc - before.alloc

ctl = Controller(load_calibration(sys.argv[1]))
short, long = np.linspace(120.0, 180.0, 10), np.linspace(120.0, 180.0, 10000)
run(ctl.params, ctl.state, ctl.out, short)
ctl.step(150.0, 140.0, 3000.0)
loop_short = allocations(lambda: run(ctl.params, ctl.state, ctl.out, short))
loop_long = allocations(lambda: run(ctl.params, ctl.state, ctl.out, long))
steps = allocations(lambda: [ctl.step(150.0, y, 3000.0) for y in (140.0, float("nan"), 141.0)])
print(loop_long - loop_short, steps, bool(ctl.learned.any()))
"""


@pytest.mark.parametrize("adaptation", [False, True])
def test_tick_allocates_nothing(tmp_path, adaptation):
    # Allocation statistics must be on before numba starts: a fresh interpreter. Unboxing the loop's
    # arguments allocates a fixed amount per call; 10 or 10 000 ticks inside must not differ.
    cal = controller_calibration().updated({"feedforward_adaptation": {"enabled": adaptation, "band_kPa": 20.0}})
    path = write_calibration(cal, tmp_path / "cal.toml")
    env = {**os.environ, "NUMBA_NRT_STATS": "1"}
    result = subprocess.run([sys.executable, "-c", ALLOCATION_PROBE, str(path)], capture_output=True, text=True,
                            env=env)
    assert result.returncode == 0, result.stderr
    assert result.stdout.split() == ["0", "0", str(adaptation)]


def test_p_i_d_over_three_ticks_by_hand():
    ctl = controller()
    # tick 1: e = 10; P = 2*10; I = 5*0.01*10; no derivative on the first tick.
    assert ctl.step(150.0, 140.0, 3000.0) == pytest.approx(30 + 20 + 0.5, rel=1e-12)
    assert (ctl.out[OUT_P], ctl.out[OUT_I], ctl.out[OUT_D]) == pytest.approx((20.0, 0.5, 0.0), rel=1e-12)
    # tick 2: e = 8; I = 0.5 + 0.4; d = (0.04*0 - (142-140))/0.05 = -40 kPa/s; D = -4.
    assert ctl.step(150.0, 142.0, 3000.0) == pytest.approx(30 + 16 + 0.9 - 4.0, rel=1e-12)
    assert ctl.out[OUT_D] == pytest.approx(-4.0, rel=1e-12)
    # tick 3: e = 7; I = 0.9 + 0.35; d = (0.04*(-40) - 1)/0.05 = -52 kPa/s; D = -5.2.
    assert ctl.step(150.0, 143.0, 3000.0) == pytest.approx(30 + 14 + 1.25 - 5.2, rel=1e-12)
    assert (ctl.out[OUT_P], ctl.out[OUT_I], ctl.out[OUT_D]) == pytest.approx((14.0, 1.25, -5.2), rel=1e-12)
    assert ctl.out[OUT_U_FF] == 30.0


@pytest.mark.parametrize(("e", "kp"), [
    (0.0, 2.0), (5.0, 2.0), (-5.0, 2.0),     # |e| <= e1: Kp0
    (10.0, 4.0), (-10.0, 4.0),               # midway: Kp0*(1 + (3-1)*0.5)
    (12.5, 5.0),                             # three quarters: Kp0*(1 + 2*0.75)
    (15.0, 6.0), (40.0, 6.0), (-40.0, 6.0),  # |e| >= e2: kp_beta*Kp0
])
def test_gain_schedule_at_e1_between_e2_and_beyond(e, kp):
    ctl = controller({"gain_schedule": {"e1": 5.0, "e2": 15.0, "kp_beta": 3.0},
                      "pid": {"Ki": 0.0, "u_lo": 0.0, "u_hi": 100.0}})
    ctl.step(150.0, 150.0 - e, 3000.0)
    assert ctl.out[OUT_KP] == pytest.approx(kp, rel=1e-12)
    assert ctl.out[OUT_P] == pytest.approx(kp * e, rel=1e-12, abs=1e-12)


@pytest.mark.parametrize(("e", "kp"), [
    (5.0, 2.0), (-5.0, 2.0),                 # |e| <= e1: Kp0 on both sides
    (10.0, 4.0), (-10.0, 1.5),               # midway: Kp0*(1 + (3-1)*0.5), Kp0*(1 + (0.5-1)*0.5)
    (-12.5, 1.25),                           # three quarters below: Kp0*(1 - 0.5*0.75)
    (15.0, 6.0), (40.0, 6.0),                # e >= e2: kp_beta*Kp0
    (-15.0, 1.0), (-40.0, 1.0),              # e <= -e2: kp_beta_neg*Kp0
])
def test_spool_assist_schedule_has_its_own_factor_below_zero_error(e, kp):
    ctl = controller({"gain_schedule": {"e1": 5.0, "e2": 15.0, "kp_beta": 3.0, "kp_beta_neg": 0.5},
                      "pid": {"Ki": 0.0, "u_lo": 0.0, "u_hi": 100.0}})
    ctl.step(150.0, 150.0 - e, 3000.0)
    assert ctl.out[OUT_KP] == pytest.approx(kp, rel=1e-12)
    assert ctl.out[OUT_P] == pytest.approx(kp * e, rel=1e-12)


def test_kp_beta_one_turns_the_schedule_off():
    ctl = controller({"gain_schedule": {"kp_beta": 1.0}, "pid": {"Ki": 0.0}})
    ctl.step(150.0, 120.0, 3000.0)
    assert ctl.out[OUT_KP] == 2.0


@pytest.mark.parametrize(("N", "kp"), [(500.0, 1.0), (2000.0, 1.0), (2500.0, 1.5), (3500.0, 2.5),
                                       (4000.0, 3.0), (9000.0, 3.0)])
def test_gain_table_over_speed_is_interpolated_and_clamped(N, kp):
    ctl = controller({"pid": {"Kp": {"N": [2000.0, 4000.0], "value": [1.0, 3.0]}, "Ki": 0.0},
                      "protection": {"N_valid_rpm": [0.0, 10000.0]}})
    ctl.step(150.0, 149.0, N)
    assert ctl.out[OUT_KP] == pytest.approx(kp, rel=1e-12)


@pytest.mark.parametrize(("r", "N", "duty"), [
    (145.0, 3000.0, (30.0 + 55.0 + 25.0 + 45.0) / 4),      # cell centre
    (130.0, 2500.0, 30.0),                                   # grid point
    (136.0, 2500.0, 30.0 + 0.2 * (55.0 - 30.0)),            # along p_ref
    (130.0, 2800.0, 30.0 + 0.3 * (25.0 - 30.0)),            # along N
    (90.0, 1000.0, 0.0),                                     # below both axes: corner held
    (240.0, 1000.0, 100.0),
    (240.0, 7000.0, 68.0),                                   # beyond both: corner held
    (175.0, 7000.0, (36.0 + 52.0) / 2),                      # beyond N only: last row
])
def test_feedforward_is_bilinear_and_clamped_at_the_edges(r, N, duty):
    cal = controller_calibration().updated({"protection": {"N_valid_rpm": [500.0, 8000.0]}})
    ctl = Controller(cal)
    assert ctl.step(r, r, N) == pytest.approx(duty, rel=1e-12)
    assert ctl.out[OUT_U_FF] == pytest.approx(duty, rel=1e-12)


@pytest.mark.parametrize(("r", "y", "N"), [(150.0, 150.0, 3000.0), (205.0, 205.0, 5200.0), (100.0, 100.0, 1500.0)])
def test_bumpless_start_first_output_equals_feedforward(r, y, N):
    ctl = Controller(controller_calibration())
    u = ctl.step(r, y, N)
    assert u == ctl.out[OUT_U_FF]
    assert (ctl.out[OUT_P], ctl.out[OUT_I], ctl.out[OUT_D]) == (0.0, 0.0, 0.0)


def test_reset_restarts_bumplessly():
    ctl = controller()
    for y in (120.0, 130.0, 135.0):
        ctl.step(150.0, y, 3000.0)
    ctl.reset()
    assert ctl.step(150.0, 150.0, 3000.0) == 30.0


@pytest.mark.parametrize(("y", "u", "sat"), [
    (100.0, 100.0, 1.0),                       # 30 + 2*50 + 2.5 > 100
    (200.0, 0.0, -1.0),                        # 30 - 2*50 - 2.5 < 0
    (148.0, 30.0 + 2 * 2 + 5 * 0.01 * 2, 0.0),  # inside the limits
])
def test_output_is_clamped_and_flags_saturation(y, u, sat):
    ctl = controller()
    assert ctl.step(150.0, y, 3000.0) == pytest.approx(u, rel=1e-12)
    assert ctl.out[OUT_SAT] == sat
    assert ctl.out[OUT_U] == pytest.approx(u, rel=1e-12)


@settings(max_examples=60, deadline=None)
@given(st.floats(80.0, 300.0), st.floats(500.0, 8000.0))
def test_feedforward_matches_scipy_grid_interpolation_on_clamped_inputs(r, N):
    cal = controller_calibration()
    grid = RegularGridInterpolator((cal.ff_N, cal.ff_p_ref), np.array(cal.ff_duty))
    point = (np.clip(N, cal.ff_N[0], cal.ff_N[-1]), np.clip(r, cal.ff_p_ref[0], cal.ff_p_ref[-1]))
    ctl = Controller(cal)
    ctl.step(r, 150.0, N)   # the feedforward does not depend on y
    assert ctl.out[OUT_U_FF] == pytest.approx(grid([point])[0], rel=1e-12, abs=1e-12)


@settings(max_examples=60, deadline=None)
@given(st.floats(500.0, 8000.0))
def test_gain_tables_match_numpy_interp(N):
    axis, values = [1200.0, 2500.0, 3000.0, 4800.0, 6500.0], [0.9, 1.4, 1.1, 0.6, 0.75]
    ctl = controller({"pid": {"Kp": {"N": axis, "value": values}, "Ki": 0.0, "Kd": 0.0}})
    ctl.step(150.0, 149.0, N)
    assert ctl.out[OUT_KP] == pytest.approx(np.interp(N, axis, values), rel=1e-12)
