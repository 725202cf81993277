"""The bench's quantities on the bus: who sends each, in which unit, and the signal map that places them.

Every peer speaks through a :class:`ecuboost.can.signalmap.SignalMap`; the shipped bus contract
``ecuboost.dbc`` is one of them (the built-in ``ecuboost_signals.toml``), a user's ECU with its own
DBC another (``--dbc THEIRS.dbc --signals MAP.toml``). wg_dc, p_ic, N and p_ref are required.
"""

import functools
from pathlib import Path

from ecuboost.can.database import default_dbc_path, native_map_path
from ecuboost.can.signalmap import load_signal_map
from ecuboost.errors import BusError

DRIVER, PLANT, ECU = "driver", "plant", "ECU"

QUANTITIES = {
    "p_ref": ("kPa", DRIVER), "N_req": ("rpm", DRIVER), "throttle_req": ("%", DRIVER),
    "wg_dc": ("%", ECU),
    "p_ic": ("kPa", PLANT), "N": ("rpm", PLANT), "throttle": ("%", PLANT), "p_amb": ("kPa", PLANT),
    "cmd_echo": ("", PLANT),
    "p_wg": ("kPa", PLANT), "wg_pos": ("%", PLANT), "p_ac": ("kPa", PLANT), "p_bc": ("kPa", PLANT),
    "p_im": ("kPa", PLANT), "m_air": ("kg/s", PLANT), "w_tc": ("rad/s", PLANT), "T_amb": ("K", PLANT),
    "ecu_mode": ("", ECU), "ecu_faults": ("", ECU), "sat": ("", ECU), "frames_rejected": ("", ECU),
    "deadline_misses": ("", ECU), "u_ff": ("%", ECU), "P": ("%", ECU), "I": ("%", ECU), "D": ("%", ECU),
    "ff_learn": ("%", ECU),
}
"""quantity -> (unit, sender). cmd_echo: the E2E counter of the newest command the plant applied."""

REQUIRED = ("wg_dc", "p_ic", "N", "p_ref")


def sent_by(signal_map, sender) -> tuple:
    """Return the mapped quantities that ``sender`` (DRIVER, PLANT, ECU) puts on the bus."""
    return tuple(q for q in signal_map.bindings if QUANTITIES[q][1] == sender)


def _check_senders(signal_map) -> None:
    """Raise BusError if one message carries quantities of two senders."""
    for message in signal_map.messages:
        senders = {QUANTITIES[q][1]: q for q in signal_map.quantities_in(message)}
        if len(senders) > 1:
            text = ", ".join(f"{q} ({who})" for who, q in senders.items())
            raise BusError(f"{signal_map.source}: message {message} carries quantities of several senders: {text}")


@functools.lru_cache(maxsize=8)
def _load(dbc, signals):
    """Load and check one (DBC, map) pair; both paths as strings."""
    signal_map = load_signal_map(signals, dbc, {q: unit for q, (unit, _) in QUANTITIES.items()}, REQUIRED)
    _check_senders(signal_map)
    return signal_map


def bus_map(dbc=None, signals=None):
    """Return the SignalMap of DBC ``dbc`` with map ``signals``; both None: the shipped ecuboost.dbc contract."""
    if (dbc is None) != (signals is None):
        raise BusError("--dbc and --signals go together: a foreign DBC needs its signal map, and a map its DBC")
    if dbc is None:
        return _load(str(default_dbc_path()), str(native_map_path()))
    return _load(str(Path(dbc)), str(Path(signals)))
