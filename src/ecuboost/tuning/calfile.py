"""Write a tuned calibration: gains and duties rounded, written commented, read back."""

import math

from ecuboost.calibration import Calibration, load_calibration, write_calibration

GAIN_DIGITS = 5
"""Significant digits kept for gains and filter time constants."""
DUTY_DECIMALS = 2
"""Decimals kept for feedforward duties (%)."""


def _significant(x, digits=GAIN_DIGITS):
    """``x`` to ``digits`` significant digits."""
    return 0.0 if x == 0 else round(x, digits - 1 - int(math.floor(math.log10(abs(x)))))


def rounded(d):
    """Calibration dict with gains to GAIN_DIGITS digits, duties to DUTY_DECIMALS."""
    pid = dict(d["pid"])
    for name in ("Kp", "Ki", "Kd", "Tf"):
        gain = pid[name]
        pid[name] = (_significant(gain) if not isinstance(gain, dict)
                     else {"N": gain["N"], "value": [_significant(v) for v in gain["value"]]})
    ff = dict(d["feedforward"])
    ff["duty"] = [[round(u, DUTY_DECIMALS) for u in row] for row in ff["duty"]]
    return {**d, "pid": pid, "feedforward": ff}


def write_tuned(d, path, header_lines) -> Calibration:
    """Write ``d`` rounded to ``path``; return it as read back."""
    return load_calibration(write_calibration(rounded(d), path, header_lines))
