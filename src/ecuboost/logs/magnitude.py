"""Pressures without a stated unit are kPa; bulk magnitudes that fit bar or Pa instead are refused."""

import numpy as np

from ecuboost import units
from ecuboost.errors import DataFormatError

PLAUSIBLE_KPA = (20.0, 600.0)
"""Where an engine's absolute pressures lie (kPa): manifold vacuum and high altitude up to high boost."""
BULK_PERCENTILES = (1.0, 99.0)
"""The part of a column whose range is judged (percentiles): a few outliers do not decide."""
OTHER_UNITS = ("bar", "psi", "hPa", "Pa")
"""Pressure units a log may hold without saying so, in the order they are named as likely."""


def _fits(low, high):
    """Whether ``low`` to ``high`` (kPa) lies within PLAUSIBLE_KPA."""
    return PLAUSIBLE_KPA[0] <= low and high <= PLAUSIBLE_KPA[1]


def likely_units(values):
    """(bulk low, bulk high, units it fits) taken as kPa; no units if kPa or none fits."""
    finite = np.asarray(values, dtype=np.float64)
    finite = finite[np.isfinite(finite)]
    if finite.size == 0:
        return None, None, ()
    low, high = (float(v) for v in np.percentile(finite, BULK_PERCENTILES))
    if _fits(low, high):
        return low, high, ()
    return low, high, tuple(u for u in OTHER_UNITS if _fits(*units.convert(np.array([low, high]), u, "kPa")))


def check_pressure(values, column, channel, where):
    """DataFormatError naming ``where`` if unit-less ``column`` fits a unit other than kPa."""
    low, high, fitting = likely_units(values)
    if not fitting:
        return
    unit = fitting[0]
    in_kpa = units.convert(np.array([low, high]), unit, "kPa")
    others = f" (or {', '.join(fitting[1:])})" if len(fitting) > 1 else ""
    raise DataFormatError(
        f"{where}: no unit stated, so kPa was assumed, but its values ({BULK_PERCENTILES[0]:g}–"
        f"{BULK_PERCENTILES[1]:g} % of samples) span {low:.4g} … {high:.4g}, outside the "
        f"{PLAUSIBLE_KPA[0]:g} … {PLAUSIBLE_KPA[1]:g} kPa of an engine's absolute pressures; as {unit}{others} "
        f"they would be {in_kpa[0]:.4g} … {in_kpa[1]:.4g} kPa: state the unit in a channel map "
        f"(--channels MAP.toml with {column} = {{ channel = \"{channel}\", unit = \"{unit}\" }})")
