"""Calibrations for tests: the controller fixture, so no test depends on the values of the shipped default."""

from pathlib import Path

from ecuboost.calibration import load_calibration

CONTROLLER_CAL_PATH = Path(__file__).parent / "data" / "controller_cal.toml"


def controller_calibration():
    """Load the controller test fixture (scalar gains, 5 x 5 feedforward map over p_ref kPa and N rpm)."""
    return load_calibration(CONTROLLER_CAL_PATH)
