"""Feedforward adaptation in the tick: the transfer by hand, bumpless by construction, bounded, frozen off target, converging."""

import numpy as np
import pytest

from ecuboost.controller import OUT_FF_LEARN, OUT_I, OUT_SAT, OUT_U, OUT_U_FF, Controller

from calibrations import controller_calibration

# Flat-free map over p_ref x N, Kp0 = 1 %/kPa, Ki = 2 %/(kPa s), no derivative, Ts = 0.01 s.
MAP = {"p_ref": [120.0, 140.0, 160.0, 180.0, 200.0], "N": [2000.0, 4000.0],
       "duty": [[10.0, 20.0, 30.0, 40.0, 50.0], [12.0, 22.0, 32.0, 42.0, 52.0]]}
BASE = {
    "Ts": 0.01,
    "pid": {"Kp": 1.0, "Ki": 2.0, "Kd": 0.0, "Tf": 0.04, "beta_d": 0.0, "u_lo": 0.0, "u_hi": 100.0},
    "gain_schedule": {"e1": 5.0, "e2": 15.0, "kp_beta": 1.0},
    "feedforward": MAP,
    "feedforward_adaptation": {"enabled": True, "rate_per_s": 2.0, "band_kPa": 3.0, "limit_pct": 10.0},
}


def calibration(changes=None):
    """Return the test calibration with BASE and ``changes`` merged in."""
    return controller_calibration().updated(BASE).updated(changes or {})


def hold(ctl, r, y, N, ticks):
    """Run ``ticks`` ticks at constant r, y (kPa) and N (rpm); return the duties (%)."""
    return np.array([ctl.step(r, y, N) for _ in range(ticks)])


def test_one_transfer_by_hand_bilinear_weights_normalised_to_the_amount():
    ctl = Controller(calibration({"feedforward_adaptation": {"band_kPa": 0.5}}))
    hold(ctl, 145.0, 144.0, 3000.0, 50)          # |e| = 1 > band: integrate only, learn nothing
    assert not ctl.learned.any()
    i_before = ctl.out[OUT_I]
    assert i_before == pytest.approx(50 * 2.0 * 0.01 * 1.0, rel=1e-12)
    ctl.step(145.0, 145.0, 3000.0)               # e = 0: one transfer of I*rate*Ts
    amount = i_before * 2.0 * 0.01
    # (145, 3000) sits at fx = 0.25 between p_ref 140 and 160, fy = 0.5 between N 2000 and 4000:
    # weights 0.375, 0.125, 0.375, 0.125, sum of squares 0.3125, so the cells get 1.2, 0.4, 1.2, 0.4 x amount.
    expected = np.zeros((2, 5))
    expected[:, 1], expected[:, 2] = 1.2 * amount, 0.4 * amount
    assert ctl.learned == pytest.approx(expected, rel=1e-12)
    assert ctl.out[OUT_FF_LEARN] == pytest.approx(amount, rel=1e-12)
    assert ctl.out[OUT_I] == pytest.approx(i_before - amount, rel=1e-12)
    map_duty = 0.5 * ((20.0 + 0.25 * 10.0) + (22.0 + 0.25 * 10.0))
    assert ctl.out[OUT_U_FF] == pytest.approx(map_duty + amount, rel=1e-12)


def test_the_integral_relaxes_into_the_table_at_rate_per_s():
    ctl = Controller(calibration())
    hold(ctl, 160.0, 156.0, 4000.0, 100)         # |e| = 4 > band: I = 100*2*0.01*4 = 8 %
    u_before = ctl.out[OUT_U_FF] + ctl.out[OUT_I]
    hold(ctl, 160.0, 160.0, 4000.0, 300)         # e = 0 at a grid point: I_n = 8 (1 - rate*Ts)^n
    assert ctl.out[OUT_I] == pytest.approx(8.0 * (1.0 - 2.0 * 0.01) ** 300, rel=1e-9)
    assert ctl.learned[1, 2] == pytest.approx(8.0 - ctl.out[OUT_I], rel=1e-9)
    assert ctl.out[OUT_U] == pytest.approx(u_before, rel=1e-12)


def test_u_is_continuous_across_transfers_the_same_duty_as_without_adaptation():
    # At one operating point (inside a map cell), inside the band and the duty limits, the transfer only
    # moves duty from I into u_ff: every output equals the non-adapting controller's to float precision
    # while the split between the two differs. (Moving to another point is where the table acts.)
    on = Controller(calibration())
    off = Controller(calibration({"feedforward_adaptation": {"enabled": False}}))
    y = 167.0 - np.random.default_rng(3).uniform(-2.5, 2.5, 3000)
    u_on = np.array([on.step(167.0, float(v), 3300.0) for v in y])
    u_off = np.array([off.step(167.0, float(v), 3300.0) for v in y])
    assert not off.learned.any() and np.count_nonzero(on.learned) == 4
    assert abs(on.out[OUT_I] - off.out[OUT_I]) > 0.1
    assert np.max(np.abs(u_on - u_off)) < 1e-12 * np.max(np.abs(u_off))


def test_each_cell_holds_the_bound_and_the_integral_keeps_the_rest():
    ctl = Controller(calibration({"feedforward_adaptation": {"limit_pct": 2.0}}))
    hold(ctl, 160.0, 155.0, 4000.0, 100)         # I = 10 %
    hold(ctl, 160.0, 160.0, 4000.0, 2000)
    assert ctl.learned[1, 2] == 2.0 and np.count_nonzero(ctl.learned) == 1
    assert ctl.out[OUT_I] == pytest.approx(8.0, rel=1e-9)
    assert ctl.out[OUT_U_FF] + ctl.out[OUT_I] == pytest.approx(32.0 + 10.0, rel=1e-12)   # map 32 % there


@pytest.mark.parametrize(("name", "changes", "build", "hold_at"), [
    # build the integral off target (|e| = 5: 0.1 % per tick), then hold inside the band
    ("saturated high", {}, (140.0, 135.0, 500), (200.0, 197.5)),   # I = 50: 52 + 2.5 + 50 >= 100
    ("saturated low", {}, (180.0, 185.0, 100), (120.0, 122.5)),    # I = -10: 12 - 2.5 - 10 <= 0
    ("off target", {}, (160.0, 155.0, 100), (160.0, 156.5)),       # |e| = 3.5 > band 3
    ("fault", {}, (160.0, 155.0, 100), (160.0, float("nan"))),
    ("overboost", {"protection": {"overboost_kPa": 159.0, "overboost_hyst_kPa": 5.0}}, (160.0, 155.0, 100),
     (160.0, 161.0)),
])
def test_learning_freezes(name, changes, build, hold_at):
    ctl = Controller(calibration(changes))
    r, y, ticks = build
    hold(ctl, r, y, 4000.0, ticks)
    i_before = ctl.out[OUT_I]
    assert abs(i_before) == pytest.approx(0.1 * ticks, rel=1e-9)
    hold(ctl, *hold_at, 4000.0, 200)
    assert not ctl.learned.any(), name
    if name in ("fault", "overboost"):
        assert ctl.out[OUT_I] == i_before and ctl.out[OUT_FF_LEARN] == 0.0
    if name.startswith("saturated"):
        assert ctl.out[OUT_SAT] != 0.0 and ctl.out[OUT_I] == i_before


def test_reset_keeps_the_learned_table_and_a_fault_holds_it():
    ctl = Controller(calibration())
    hold(ctl, 160.0, 156.0, 4000.0, 100)
    hold(ctl, 160.0, 160.0, 4000.0, 100)
    table = ctl.learned.copy()
    ctl.reset()
    hold(ctl, 160.0, float("nan"), 4000.0, 5)
    assert np.array_equal(ctl.learned, table) and table[1, 2] > 0.0


class FirstOrderPlant:
    """Boost y = 100 kPa + 2 kPa/% * u in steady state, time constant 0.4 s, stepped at Ts."""

    def __init__(self, Ts):
        self.y, self.a = 120.0, Ts / 0.4

    def step(self, u):
        """Advance one tick with duty u (%); return the boost (kPa)."""
        self.y += self.a * (100.0 + 2.0 * u - self.y)
        return self.y


@pytest.mark.parametrize("error", [-0.2, 0.2])
def test_adaptation_converges_on_a_plant_with_a_wrong_map(error):
    # The exact map is u = (r - 100)/2; the calibration's is off by `error` of it. Steps 140 <-> 180 kPa
    # at 3000 rpm: the cells around both points learn the map error and the integral ends near zero.
    exact = np.array([(np.array(MAP["p_ref"]) - 100.0) / 2.0] * 2)
    wrong = {"feedforward": {"duty": (exact * (1.0 + error)).tolist()},
             "pid": {"Kp": 0.2, "Ki": 0.6}, "feedforward_adaptation": {"rate_per_s": 0.5}}
    ctl = Controller(calibration(wrong))
    plant = FirstOrderPlant(ctl.cal.Ts)
    y = plant.y
    for r in [140.0, 180.0] * 8:
        for _ in range(1500):
            y = plant.step(ctl.step(r, y, 3000.0))
    learned_at = {r: ctl.learned[:, MAP["p_ref"].index(r)] for r in (140.0, 180.0)}
    for r, cells in learned_at.items():
        assert cells == pytest.approx([-error * (r - 100.0) / 2.0] * 2, abs=0.05)
    assert abs(ctl.out[OUT_I]) < 0.05 and abs(y - 180.0) < 0.01
    assert np.abs(ctl.learned).max() <= ctl.cal.adapt_limit_pct
