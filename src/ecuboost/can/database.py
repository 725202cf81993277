"""DBC files loaded with cantools, E2E profile 2 data IDs attached where a signal map asks.

IDs go to ``Message.autosar.e2e`` so cantools' profile 2 functions apply; ``ecuboost.dbc`` lists
them in attribute ``E2EDataIDList`` (16, one per counter value).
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
    """Path of the shipped DBC."""
    return Path(str(resources.files("ecuboost") / "data" / "ecuboost.dbc"))


def native_map_path() -> Path:
    """Path of the shipped DBC's signal map."""
    return Path(str(resources.files("ecuboost") / "data" / "ecuboost_signals.toml"))


def e2e_signals(message):
    """(CRC, Counter) signal names at the profile 2 positions of ``message``, or None."""
    found = {(s.start, s.length): s.name for s in message.signals
             if s.byte_order == "little_endian" and not s.is_signed and s.multiplexer_ids is None}
    names = tuple(found.get(place) for place in E2E_LAYOUT)
    return None if None in names else names


def _attach_e2e(message, data_ids, path) -> None:
    """Set ``message.autosar.e2e`` to profile 2 with 16 ``data_ids``."""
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
    """The 16 data IDs of attribute E2EDataIDList, None if absent or malformed."""
    attribute = message.dbc.attributes.get("E2EDataIDList") if message.dbc is not None else None
    try:
        ids = [int(text, 0) for text in (attribute.value if attribute is not None else "").split()]
    except ValueError:
        return None
    return ids if len(ids) == 16 and all(0 <= i <= 255 for i in ids) else None


@functools.lru_cache(maxsize=8)
def load_database(path=None, e2e=()):
    """cantools database of ``path`` (default shipped); ``e2e``: ((message, 16 IDs), ...)."""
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
    """Whether ``message`` has an E2E profile 2 header."""
    return message.autosar is not None and message.autosar.e2e is not None
