"""The [integral] structure: no dead zone, Ki scheduled on |e| after a held reference, the predicted error, the bounds."""

import math

import numpy as np
import pytest

from ecuboost.calibration import Calibration
from ecuboost.controller import OUT_FF_LEARN, OUT_I, OUT_SAT, Controller
from ecuboost.errors import CalibrationError

KI = 0.8     # %/(kPa s)
TS = 0.01    # s
TF = 0.05    # s
N = 3000.0   # rpm


def calibration(integral=None, adaptation=None, **pid):
    """A PI(D) calibration mapping, flat feedforward 40 %, with the [integral] and adaptation tables given."""
    d = {
        "Ts": TS,
        "pid": {"Kp": 0.0, "Ki": KI, "Kd": 0.0, "Tf": TF, "beta_d": 0.0, "u_lo": 0.0, "u_hi": 100.0, **pid},
        "gain_schedule": {"e1": 5.0, "e2": 15.0, "kp_beta": 1.0},
        "feedforward": {"p_ref": [100.0, 200.0], "N": [1000.0, 6000.0], "duty": [[40.0, 40.0], [40.0, 40.0]]},
        "protection": {"overboost_kPa": 300.0, "overboost_hyst_kPa": 10.0, "failsafe_duty": pid.get("u_lo", 0.0),
                       "y_valid_kPa": [20.0, 400.0], "r_valid_kPa": [80.0, 300.0], "N_valid_rpm": [500.0, 8000.0]},
    }
    if integral is not None:
        d["integral"] = {"enabled": True, "limit_rel": 10.0, "limit_pct": 100.0, **integral}
    if adaptation is not None:
        d["feedforward_adaptation"] = {"enabled": True, **adaptation}
    return Calibration.from_dict(d, "cal.toml")


def test_the_band_is_refused_with_the_integral_structure():
    with pytest.raises(CalibrationError, match=r"cal\.toml: pid\.i_band_kPa: must be absent"):
        calibration({}, i_band_kPa=5.0)


def test_it_integrates_at_a_large_error_where_the_band_holds():
    banded, bounded = Controller(calibration(i_band_kPa=10.0)), Controller(calibration({}))
    for _ in range(100):                       # e = 30 kPa for 1 s
        banded.step(150.0, 120.0, N)
        bounded.step(150.0, 120.0, N)
    assert banded.out[OUT_I] == 0.0
    assert bounded.out[OUT_I] == pytest.approx(100 * KI * TS * 30.0, rel=1e-12)   # 24 %


@pytest.mark.parametrize(("e", "factor"), [(2.0, 1.0), (5.0, 1.0), (10.0, 2.0), (15.0, 3.0), (40.0, 3.0),
                                           (-10.0, 2.0)])
def test_ki_follows_its_schedule_on_the_error_once_the_reference_was_held(e, factor):
    ctl = Controller(calibration({"ki_e1_kPa": 5.0, "ki_e2_kPa": 15.0, "ki_beta": 3.0, "ki_after_s": 0.495}))
    ctl.step(150.0, 150.0, N)                  # reference set; held from now on
    for _ in range(49):                        # held 0.01 ... 0.49 s: Ki itself
        ctl.step(150.0, 150.0 - e, N)
    assert ctl.out[OUT_I] == pytest.approx(49 * KI * TS * e, rel=1e-12)
    before = ctl.out[OUT_I]
    ctl.step(150.0, 150.0 - e, N)              # held 0.50 s (>= 0.495): the schedule's factor
    assert ctl.out[OUT_I] - before == pytest.approx(factor * KI * TS * e, rel=1e-9)


def test_a_reference_move_restarts_the_hold_and_with_it_ki():
    ctl = Controller(calibration({"ki_e1_kPa": 0.0, "ki_e2_kPa": 1.0, "ki_beta": 5.0, "ki_after_s": 0.1}))
    for _ in range(20):
        ctl.step(150.0, 140.0, N)
    before = ctl.out[OUT_I]
    ctl.step(180.0, 170.0, N)                  # moved 30 kPa (> band_kPa 3): Ki again
    assert ctl.out[OUT_I] - before == pytest.approx(KI * TS * 10.0, rel=1e-9)


def test_it_integrates_the_error_predicted_lead_s_ahead():
    lead = 0.4
    ctl = Controller(calibration({"lead_s": lead}))
    ctl.step(150.0, 120.0, N)                  # first tick: no derivative step, e = 30
    i1 = KI * TS * 30.0
    assert ctl.out[OUT_I] == pytest.approx(i1, rel=1e-12)
    ctl.step(150.0, 125.0, N)                  # y rose 5 kPa: d = -5/(Tf + Ts) kPa/s (eq. 3.4 on -y)
    d = -5.0 / (TF + TS)
    assert ctl.out[OUT_I] == pytest.approx(i1 + KI * TS * (25.0 + lead * d), rel=1e-12)


def test_an_approach_as_fast_as_the_lead_leaves_the_integral_where_it_was():
    lead, tau = 0.3, 0.3                       # y = r - 30 exp(-t/tau): the area of e is 30 tau
    ctl = Controller(calibration({"lead_s": lead}, Tf=0.001))
    for k in range(400):
        ctl.step(150.0, 150.0 - 30.0 * math.exp(-k * TS / tau), N)
    assert abs(ctl.out[OUT_I]) < 0.05 * KI * 30.0 * tau    # without the lead: KI * 30 tau = 7.2 %


def test_the_integral_is_bounded_around_the_feedforward():
    ctl = Controller(calibration({"limit_rel": 0.25, "limit_pct": 2.0}))
    for _ in range(1000):
        ctl.step(150.0, 100.0, N)
    assert ctl.out[OUT_I] == pytest.approx(0.25 * 40.0 + 2.0)       # 12 %
    for _ in range(1000):
        ctl.step(150.0, 200.0, N)
    assert ctl.out[OUT_I] == pytest.approx(-12.0)


def test_the_integral_never_exceeds_the_authority_left_to_the_duty_limits():
    ctl = Controller(calibration({}, u_lo=35.0, u_hi=50.0))
    for _ in range(1000):
        ctl.step(150.0, 100.0, N)
    assert ctl.out[OUT_I] == pytest.approx(10.0) and ctl.out[OUT_SAT] == 1.0    # u_hi - u_ff
    for _ in range(1000):
        ctl.step(150.0, 200.0, N)
    assert ctl.out[OUT_I] == pytest.approx(-5.0) and ctl.out[OUT_SAT] == -1.0   # u_lo - u_ff


def test_no_learning_until_the_reference_was_held_settle_s():
    ctl = Controller(calibration({}, adaptation={"rate_per_s": 1.0, "band_kPa": 3.0, "settle_s": 0.5}))
    for _ in range(30):                        # build an integral at e = 2 kPa (inside the band)
        ctl.step(150.0, 148.0, N)
    assert ctl.out[OUT_FF_LEARN] == 0.0
    for _ in range(25):                        # held 0.5 s from the second tick on: learning starts
        ctl.step(150.0, 148.0, N)
    assert ctl.out[OUT_FF_LEARN] > 0.0
    table = ctl.learned.copy()
    for _ in range(40):                        # a 30 kPa move: no learning for settle_s again
        ctl.step(180.0, 178.0, N)
    assert np.array_equal(ctl.learned, table)
    for _ in range(20):
        ctl.step(180.0, 178.0, N)
    assert not np.array_equal(ctl.learned, table)


def test_a_band_written_as_inf_is_no_band_and_goes_with_the_integral():
    cal = calibration({}, i_band_kPa=math.inf)
    assert cal.i_band_kPa == calibration({}).i_band_kPa and "i_band_kPa" not in cal.to_dict()["pid"]
    with pytest.raises(CalibrationError, match=r"pid\.i_band_kPa: must be finite"):
        calibration(None, i_band_kPa=-math.inf)
