"""The bench's quantities on the bus: who sends each, in which unit, and the signal map placing them
(the shipped ``ecuboost.dbc`` or the user's DBC with ``--signals``).
"""

import functools
from pathlib import Path

from ecuboost.can.signalmap import open_signal_map
from ecuboost.errors import BusError
from ecuboost.units import QUANTITY_UNITS

DRIVER, PLANT, ECU = "driver", "plant", "ECU"

SENDERS = {
    "p_ref": DRIVER, "N_req": DRIVER, "throttle_req": DRIVER,
    "wg_dc": ECU,
    "p_ic": PLANT, "N": PLANT, "throttle": PLANT, "p_amb": PLANT, "cmd_echo": PLANT, "p_wg": PLANT, "wg_pos": PLANT,
    "p_ac": PLANT, "p_bc": PLANT, "p_im": PLANT, "m_air": PLANT, "w_tc": PLANT, "T_amb": PLANT,
    "ecu_mode": ECU, "ecu_faults": ECU, "sat": ECU, "frames_rejected": ECU, "deadline_misses": ECU, "u_ff": ECU,
    "P": ECU, "I": ECU, "D": ECU, "ff_learn": ECU,
}
"""quantity -> its sender on the bus (units: ecuboost.units.QUANTITY_UNITS). cmd_echo: the E2E counter of the
newest command the plant applied."""

REQUIRED = ("wg_dc", "p_ic", "N", "p_ref")


def sent_by(signal_map, sender) -> tuple:
    """Return the mapped quantities that ``sender`` (DRIVER, PLANT, ECU) puts on the bus."""
    return tuple(q for q in signal_map.bindings if SENDERS[q] == sender)


def _check_senders(signal_map) -> None:
    """Raise BusError if one message carries quantities of two senders."""
    for message in signal_map.messages:
        senders = {SENDERS[q]: q for q in signal_map.quantities_in(message)}
        if len(senders) > 1:
            text = ", ".join(f"{q} ({who})" for who, q in senders.items())
            raise BusError(f"{signal_map.source}: message {message} carries quantities of several senders: {text}")


@functools.lru_cache(maxsize=8)
def _load(dbc, signals):
    """Load and check one (DBC, map) pair (both None: the shipped contract)."""
    signal_map = open_signal_map(dbc, signals, {q: QUANTITY_UNITS[q] for q in SENDERS}, REQUIRED)
    _check_senders(signal_map)
    return signal_map


def bus_map(dbc=None, signals=None):
    """Return the SignalMap of ``dbc`` with map ``signals`` (both None: the shipped contract)."""
    return _load(*(None if path is None else str(Path(path)) for path in (dbc, signals)))
