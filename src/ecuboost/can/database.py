"""DBC files loaded with cantools, with AUTOSAR E2E profile 2 settings attached where a signal map asks.

:func:`load_database` copies the data IDs of each protected message into its cantools
``Message.autosar.e2e``, so that ``cantools.autosar.apply_profile2_crc`` / ``check_profile2_crc``
protect and check those messages exactly as cantools implements AUTOSAR E2E profile 2. The shipped
``ecuboost.dbc`` lists its data IDs in the attribute ``E2EDataIDList`` (16 IDs, one per counter value).
"""

import functools
from importlib import resources
from pathlib import Path

import cantools
from cantools.database.can.formats.arxml.end_to_end_properties import AutosarEnd2EndProperties
from cantools.database.can.formats.arxml.message_specifics import AutosarMessageSpecifics

from ecuboost.errors import BusError
from ecuboost.inputfile import check_regular

E2E_LAYOUT = ((0, 8), (8, 4))
"""(start bit, length) of the profile 2 CRC (byte 0) and Counter (low nibble of byte 1), little endian."""


def default_dbc_path() -> Path:
    """Return the path of the DBC shipped with the package."""
    return Path(str(resources.files("ecuboost") / "data" / "ecuboost.dbc"))


def native_map_path() -> Path:
    """Return the path of the built-in signal map of ``ecuboost.dbc``."""
    return Path(str(resources.files("ecuboost") / "data" / "ecuboost_signals.toml"))


def e2e_signals(message):
    """Return the names of the (CRC, Counter) signals of cantools ``message`` at the profile 2 positions, or None."""
    found = {(s.start, s.length): s.name for s in message.signals
             if s.byte_order == "little_endian" and not s.is_signed and s.multiplexer_ids is None}
    names = tuple(found.get(place) for place in E2E_LAYOUT)
    return None if None in names else names


def _attach_e2e(message, data_ids, path) -> None:
    """Fill ``message.autosar.e2e`` with profile 2 and ``data_ids`` (16 IDs, one per counter value)."""
    if e2e_signals(message) is None:
        raise BusError(f"{path}: message {message.name}: E2E profile 2 needs a CRC signal at bits 0..7 and a "
                       f"counter at bits 8..11 (unsigned, little endian)")
    e2e = AutosarEnd2EndProperties()
    e2e.category = "PROFILE_02"
    e2e.data_ids = list(data_ids)
    e2e.payload_length = message.length
    specifics = AutosarMessageSpecifics()
    specifics._e2e = e2e
    message.autosar = specifics


def e2e_data_ids_attribute(message):
    """Return the 16 data IDs of the DBC attribute E2EDataIDList of cantools ``message`` (None if absent or malformed)."""
    attribute = message.dbc.attributes.get("E2EDataIDList") if message.dbc is not None else None
    try:
        ids = [int(text, 0) for text in (attribute.value if attribute is not None else "").split()]
    except ValueError:
        return None
    return ids if len(ids) == 16 and all(0 <= i <= 255 for i in ids) else None


@functools.lru_cache(maxsize=8)
def load_database(path=None, e2e=()):
    """Load a DBC (default: the packaged one) with cantools; ``e2e``: ((message, 16 data IDs), ...) to protect."""
    path = Path(path) if path is not None else default_dbc_path()
    check_regular(path, BusError)
    try:
        db = cantools.database.load_file(str(path), database_format="dbc")
    except FileNotFoundError:
        raise BusError(f"{path}: no such DBC file") from None
    except (cantools.database.UnsupportedDatabaseFormatError, ValueError, OSError) as exc:
        raise BusError(f"{path}: cannot load DBC: {exc}") from exc
    for name, data_ids in e2e:
        _attach_e2e(db.get_message_by_name(name), data_ids, path)
    return db


def is_e2e_protected(message) -> bool:
    """Tell whether cantools ``message`` carries an E2E profile 2 header."""
    return message.autosar is not None and message.autosar.e2e is not None
