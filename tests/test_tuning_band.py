"""The integrator band the tune chooses: on a plant whose rise is slow, it removes overshoot the integrator causes."""

import pytest

from ecuboost.tuning import pipeline, rules, verify
from ecuboost.tuning.experiments import SimRig
from ecuboost.tuning.study import Rows
from ecuboost.tuning.studies import SCHEDULE_OFF

from calibrations import controller_calibration

SLOW = (("actuator.delay_s", 0.2),)   # twice the shipped actuator delay: the boost rises late


@pytest.fixture(scope="module")
def steps():
    """Tune 4500 rpm on the slow plant; return {band: [up row, down row]} without and with an 8 kPa band."""
    result = pipeline.tune_speed(SimRig(verify.plant_parameters(None, SLOW)), 4500.0)
    rows = {}
    for band in (None, 8.0):
        cal = pipeline.calibration_dict(controller_calibration(), [result], 1.3, SCHEDULE_OFF, "test", i_band_kPa=band)
        assert cal["pid"].get("i_band_kPa") == band
        cases = verify.speed_cases([result], cal, plants={verify.NOMINAL: SLOW})   # the slow plant as nominal
        rows[band] = Rows(row for case in cases for row in verify.run_case(case))
    return rows


def test_band_reduces_overshoot_on_a_slow_plant_without_slowing_the_rise(steps):
    for off, on in zip(steps[None], steps[8.0]):
        assert off.overshoot_kPa > rules.OVERSHOOT_TARGET_KPA        # the integrator's overshoot is there ...
        assert on.overshoot_kPa < 0.6 * off.overshoot_kPa          # ... and the band takes most of it away
        assert on.rise_s <= (1.0 + rules.BAND_MAX_SLOWDOWN) * off.rise_s + 0.01   # one 10 ms row
        assert on.settling_s < off.settling_s and on.iae_kPa_s < off.iae_kPa_s
        assert not on.oscillating
    assert steps[8.0].at(4500.0, "up").overshoot_kPa <= rules.OVERSHOOT_TARGET_KPA


def test_the_band_study_adopts_the_band_here(steps):
    effect = rules.band_effect(steps[None], steps[8.0])
    assert effect.excess_change_kPa < 0 and effect.unsettled == 0 and effect.oscillating <= 0
    assert rules.choose_band([effect]) == 0
