"""Write a tuned calibration as a compact, commented TOML file that ``load_calibration`` reads back unchanged.

tomli_w writes neither comments nor one-line arrays, so the calibration layout (scalars, gain
tables, axes, the duty table) is rendered here; the file is then read back with tomllib through
``load_calibration`` and compared with what was meant, so a rendering fault can never ship.
"""

import json
import math

from ecuboost.calibration import Calibration, load_calibration
from ecuboost.errors import CalibrationError

GAIN_DIGITS = 5
"""Significant digits kept for gains and filter time constants."""
DUTY_DECIMALS = 2
"""Decimals kept for feedforward duties (%)."""

COMMENTS = {
    "Ts": "controller tick [s]",
    "pid": "IMC-PID of thesis eq. 3.3 per engine speed, tables over N [rpm] interpolated and clamped at the ends",
    "pid.Kp": "Kp0 = 2*T*zeta/((lambda+delay)*K) [%/kPa]",
    "pid.Ki": "Ki = 1/((lambda+delay)*K) [%/(kPa s)]",
    "pid.Kd": "Kd = T^2/((lambda+delay)*K) [% s/kPa]",
    "pid.Tf": "derivative filter of eq. 3.4: Tf = T/(2*zeta)/10, at least 2*Ts [s]",
    "pid.beta_d": "derivative setpoint weight: e_d = beta_d*r - y (0 = derivative on measurement)",
    "pid.i_band_kPa": "integrator band: integrate only while |e| <= i_band_kPa [kPa] (tune's band study)",
    "pid.u_lo": "lowest duty [%]",
    "pid.u_hi": "highest duty [%]",
    "gain_schedule": "thesis 4.2.1: Kp0 for |e| <= e1, rising linearly to kp_beta*Kp0 at |e| = e2, constant beyond",
    "gain_schedule.e1": "[kPa]",
    "gain_schedule.e2": "[kPa]",
    "gain_schedule.kp_beta": "[-]; 1 switches the schedule off",
    "feedforward": "duty [%] that held boost p_ref in steady state in the duty sweeps; bilinear, clamped at the edges",
    "feedforward.p_ref": "axis [kPa]",
    "feedforward.N": "axis [rpm]",
    "feedforward.duty": "[%] one row per N, one column per p_ref",
    "protection": "kept from the base calibration",
    "protection.overboost_kPa": "measured boost above this forces failsafe_duty ...",
    "protection.overboost_hyst_kPa": "... until it falls below overboost_kPa - overboost_hyst_kPa",
    "protection.failsafe_duty": "[%] output on bad input or overboost (wastegate at spring pressure)",
    "protection.y_valid_kPa": "accepted measured boost p_ic [kPa]",
    "protection.r_valid_kPa": "accepted boost reference [kPa]",
    "protection.N_valid_rpm": "accepted engine speed [rpm]",
}


def _significant(x, digits=GAIN_DIGITS):
    """Round ``x`` to ``digits`` significant digits."""
    return 0.0 if x == 0 else round(x, digits - 1 - int(math.floor(math.log10(abs(x)))))


def rounded(d):
    """Calibration dict with gains to GAIN_DIGITS significant digits and duties to DUTY_DECIMALS decimals."""
    pid = dict(d["pid"])
    for name in ("Kp", "Ki", "Kd", "Tf"):
        gain = pid[name]
        pid[name] = (_significant(gain) if not isinstance(gain, dict)
                     else {"N": gain["N"], "value": [_significant(v) for v in gain["value"]]})
    ff = dict(d["feedforward"])
    ff["duty"] = [[round(u, DUTY_DECIMALS) for u in row] for row in ff["duty"]]
    return {**d, "pid": pid, "feedforward": ff}


def _value(v):
    """TOML text of a number, string, list or {N, value} table."""
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_value(x)}" for k, x in v.items()) + " }"
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    return repr(float(v))


def _comment(key):
    """Comment lines for dotted ``key`` (none if it has no comment)."""
    return [f"# {COMMENTS[key]}"] if key in COMMENTS else []


def render(d, header_lines):
    """TOML text of calibration dict ``d`` (file layout) with ``header_lines`` and a comment per key."""
    lines = [f"# {line}".rstrip() for line in header_lines] + [""]
    for key, value in d.items():
        if not isinstance(value, dict):
            lines += _comment(key) + [f"{key} = {_value(value)}"]
    for section, table in d.items():
        if not isinstance(table, dict):
            continue
        lines += ["", *_comment(section), f"[{section}]"]
        for key, value in table.items():
            lines += _comment(f"{section}.{key}")
            if section == "feedforward" and key == "duty":
                rows = [f"    {_value(row)},  # {N:g} rpm" for row, N in zip(value, table["N"])]
                lines += [f"{key} = ["] + rows + ["]"]
            else:
                lines.append(f"{key} = {_value(value)}")
    return "\n".join(lines) + "\n"


def write_tuned(d, path, header_lines) -> Calibration:
    """Write calibration dict ``d`` (rounded, commented) to ``path``; return it as loaded back from the file."""
    d = rounded(d)
    expected = Calibration.from_dict(d, str(path))
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(render(d, header_lines))
    loaded = load_calibration(path)
    if loaded.to_dict() != expected.to_dict():
        raise CalibrationError(f"{path}: written calibration does not read back as written")
    return loaded
