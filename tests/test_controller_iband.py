"""The optional integrator band pid.i_band_kPa (a number or a table over N): integrate only while |e| <= band."""

import math

import numpy as np
import pytest

from ecuboost.calibration import Calibration, Gain
from ecuboost.controller import OUT_I, Controller, pack
from ecuboost.controller.layout import P_I_BAND_LEN, P_I_BAND_OFF
from ecuboost.errors import CalibrationError

KI = 0.8     # %/(kPa s)
TS = 0.01    # s


def calibration_dict(**pid_extra):
    """Return a minimal PI calibration mapping (flat feedforward 40 %) with extra [pid] keys."""
    return {
        "Ts": TS,
        "pid": {"Kp": 0.2, "Ki": KI, "Kd": 0.0, "Tf": 0.05, "beta_d": 0.0, "u_lo": 0.0, "u_hi": 100.0,
                **pid_extra},
        "gain_schedule": {"e1": 5.0, "e2": 15.0, "kp_beta": 1.0},
        "feedforward": {"p_ref": [100.0, 200.0], "N": [1000.0, 6000.0], "duty": [[40.0, 40.0], [40.0, 40.0]]},
        "protection": {"overboost_kPa": 300.0, "overboost_hyst_kPa": 10.0, "failsafe_duty": 0.0,
                       "y_valid_kPa": [20.0, 400.0], "r_valid_kPa": [80.0, 300.0], "N_valid_rpm": [500.0, 8000.0]},
    }


def test_absent_band_means_always_integrate_and_is_not_written_back():
    cal = Calibration.from_dict(calibration_dict(), "cal.toml")
    params = pack(cal)
    assert cal.i_band_kPa == Gain((), (math.inf,))
    assert params[P_I_BAND_LEN] == 1 and params[int(params[P_I_BAND_OFF]) + 1] == math.inf
    assert "i_band_kPa" not in cal.to_dict()["pid"]


def test_band_round_trips_through_the_file_layout():
    cal = Calibration.from_dict(calibration_dict(i_band_kPa=6.5), "cal.toml")
    assert cal.to_dict()["pid"]["i_band_kPa"] == 6.5
    assert Calibration.from_dict(cal.to_dict()).i_band_kPa == Gain((), (6.5,))
    table = {"N": [2500.0, 4000.0], "value": [4.0, 10.0]}
    cal = Calibration.from_dict(calibration_dict(i_band_kPa=table), "cal.toml")
    assert cal.to_dict()["pid"]["i_band_kPa"] == table
    assert Calibration.from_dict(cal.to_dict()).i_band_kPa == Gain((2500.0, 4000.0), (4.0, 10.0))


@pytest.mark.parametrize("bad", [0.0, -3.0, "wide", float("nan"), {"N": [2500.0, 4000.0], "value": [4.0, 0.0]},
                                 {"N": [4000.0, 2500.0], "value": [4.0, 6.0]}, {"N": [2500.0], "value": [4.0, 6.0]}])
def test_bad_band_is_named(bad):
    with pytest.raises(CalibrationError, match=r"cal\.toml: pid\.i_band_kPa"):
        Calibration.from_dict(calibration_dict(i_band_kPa=bad), "cal.toml")


def test_integral_holds_outside_the_band_and_sums_ki_ts_e_inside():
    ctl = Controller(Calibration.from_dict(calibration_dict(i_band_kPa=5.0)))
    for _ in range(10):          # |e| = 12 kPa > 5: held at 0
        ctl.step(150.0, 138.0, 3000.0)
    assert ctl.out[OUT_I] == 0.0
    ctl.step(150.0, 145.0, 3000.0)   # |e| = 5 kPa: on the band edge, integrates
    assert ctl.out[OUT_I] == pytest.approx(KI * TS * 5.0, rel=1e-12)
    ctl.step(150.0, 152.0, 3000.0)   # e = -2 kPa
    assert ctl.out[OUT_I] == pytest.approx(KI * TS * 3.0, rel=1e-12)


def test_band_over_n_is_interpolated_and_clamped_at_the_ends():
    table = {"N": [2000.0, 4000.0], "value": [2.0, 10.0]}     # 6 kPa at 3000 rpm, 2 below 2000, 10 above 4000
    for N, e_in, e_out in ((3000.0, 6.0, 6.5), (1500.0, 2.0, 2.5), (5000.0, 10.0, 10.5)):
        ctl = Controller(Calibration.from_dict(calibration_dict(i_band_kPa=table)))
        ctl.step(150.0, 150.0 - e_out, N)          # just outside the band at N: held
        assert ctl.out[OUT_I] == 0.0
        ctl.step(150.0, 150.0 - e_in, N)           # on the band edge at N: integrates
        assert ctl.out[OUT_I] == pytest.approx(KI * TS * e_in, rel=1e-12)


def overshoot_kPa(cal, tau_s=0.6, gain_kPa_per_pct=1.0, seconds=12.0):
    """Return the overshoot (kPa) of a 130 -> 160 kPa reference step on a first-order plant with exact feedforward."""
    offset = 130.0 - gain_kPa_per_pct * 40.0          # plant holds 130 kPa at 40 % duty
    duty = {"p_ref": [100.0, 180.0], "N": [1000.0, 6000.0],
            "duty": [[(p - offset) / gain_kPa_per_pct for p in (100.0, 180.0)]] * 2}
    ctl = Controller(Calibration.from_dict({**cal, "feedforward": duty}))
    y, peak = 130.0, 130.0
    for _ in range(int(seconds / TS)):
        u = ctl.step(160.0, y, 3000.0)
        y += TS / tau_s * (offset + gain_kPa_per_pct * u - y)
        peak = max(peak, y)
    assert abs(y - 160.0) < 0.5    # settled at the reference either way
    return peak - 160.0


def test_band_cuts_the_overshoot_of_a_slow_rise_with_exact_feedforward():
    without = overshoot_kPa(calibration_dict())
    with_band = overshoot_kPa(calibration_dict(i_band_kPa=3.0))
    assert without > 1.0                 # the integral collected during the rise comes back as overshoot
    assert with_band < 0.5 * without


def test_band_changes_nothing_while_the_error_stays_inside_it():
    free = Controller(Calibration.from_dict(calibration_dict()))
    banded = Controller(Calibration.from_dict(calibration_dict(i_band_kPa=50.0)))
    rng = np.random.default_rng(3)
    for y in 150.0 + rng.normal(0.0, 5.0, 300):
        assert banded.step(150.0, y, 3000.0) == free.step(150.0, y, 3000.0)
