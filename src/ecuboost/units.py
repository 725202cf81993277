"""The one unit table: base value = value * scale + offset, bases kPa, K, rpm, %, kg/s, s."""

import math

from ecuboost.errors import EcuboostError

RPM_PER_RAD_S = 30.0 / math.pi
LB_KG = 0.45359237
PSI_KPA = 6.894757293168361

UNITS = {
    # pressure, base kPa
    "kPa": ("pressure", 1.0, 0.0), "Pa": ("pressure", 1e-3, 0.0), "hPa": ("pressure", 0.1, 0.0),
    "mbar": ("pressure", 0.1, 0.0), "bar": ("pressure", 100.0, 0.0), "psi": ("pressure", PSI_KPA, 0.0),
    # temperature, base K
    "K": ("temperature", 1.0, 0.0), "degC": ("temperature", 1.0, 273.15),
    "degF": ("temperature", 5.0 / 9.0, 273.15 - 32.0 * 5.0 / 9.0),
    # rotational speed, base rpm
    "rpm": ("speed", 1.0, 0.0), "rad/s": ("speed", RPM_PER_RAD_S, 0.0),
    # ratio, base %
    "%": ("ratio", 1.0, 0.0),
    # mass flow, base kg/s
    "kg/s": ("mass flow", 1.0, 0.0), "g/s": ("mass flow", 1e-3, 0.0), "kg/h": ("mass flow", 1.0 / 3600.0, 0.0),
    "lb/min": ("mass flow", LB_KG / 60.0, 0.0),
    # time, base s
    "s": ("time", 1.0, 0.0), "ms": ("time", 1e-3, 0.0),
}


ALIASES = {
    "°c": "degC", "*c": "degC", "c": "degC", "deg c": "degC", "celsius": "degC", "ºc": "degC",
    "°f": "degF", "*f": "degF", "f": "degF", "deg f": "degF", "fahrenheit": "degF", "ºf": "degF", "kelvin": "K",
    "psia": "psi", "psig": "psi",
    "rad/sec": "rad/s", "1/min": "rpm", "u/min": "rpm", "r/min": "rpm", "min-1": "rpm",
    "pct": "%", "percent": "%",
    "g/sec": "g/s", "kg/hr": "kg/h", "lbs/min": "lb/min", "lbm/min": "lb/min",
    "sec": "s", "secs": "s", "second": "s", "seconds": "s", "msec": "ms", "millisecond": "ms", "milliseconds": "ms",
}
"""Other spellings logs use (lower case) -> the unit's name in UNITS."""

QUANTITY_UNITS = {
    "t": "s", "N": "rpm", "wg_dc": "%", "p_ic": "kPa", "p_amb": "kPa", "T_amb": "K", "m_air": "kg/s", "throttle": "%",
    "p_ref": "kPa", "p_wg": "kPa", "wg_pos": "%", "p_ac": "kPa", "p_bc": "kPa", "p_im": "kPa", "w_tc": "rad/s",
    "N_req": "rpm", "throttle_req": "%", "u_ff": "%", "u_fb": "%", "P": "%", "I": "%", "D": "%", "ff_learn": "%",
    "cmd_echo": "", "ecu_mode": "", "ecu_faults": "", "sat": "", "frames_rejected": "", "deadline_misses": "",
}
"""The one signal -> unit table: every quantity of the measured-data schema, of the bus and of the analysis (u_fb, the
feedback share wg_dc - u_ff); "": a count or code."""


class UnitError(EcuboostError, ValueError):
    """Unit unknown or not convertible to the one asked for."""


def canonical(name):
    """UNITS name of ``name`` (exact, any case, alias); UnitError listing known units."""
    if name in UNITS:
        return name
    folded = {key.lower(): key for key in UNITS}
    spelling = str(name).strip().lower()
    if spelling in folded:
        return folded[spelling]
    if spelling in ALIASES:
        return ALIASES[spelling]
    raise UnitError(f"unknown unit {name!r} (known: {', '.join(UNITS)})")


def lookup(name):
    """(dimension, scale, offset) of unit ``name``; UnitError."""
    return UNITS[canonical(name)]


def conversion(source, target):
    """(scale, offset): target = source * scale + offset; UnitError if incompatible."""
    dim_s, scale_s, offset_s = lookup(source)
    dim_t, scale_t, offset_t = lookup(target)
    if dim_s != dim_t:
        raise UnitError(f"unit {source!r} ({dim_s}) cannot be converted to {target!r} ({dim_t})")
    return scale_s / scale_t, (offset_s - offset_t) / scale_t


def convert(values, source, target):
    """``values`` from unit ``source`` to ``target``; UnitError if incompatible."""
    scale, offset = conversion(source, target)
    return values * scale + offset
