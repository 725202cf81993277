"""The bus contract: ``ecuboost.dbc`` loaded with cantools, with its E2E profile 2 settings attached.

Safety-relevant messages carry the DBC attributes ``E2EProfile "P02"`` and ``E2EDataIDList``
(16 data IDs, one per counter value). :func:`load_database` copies them into each cantools
``Message.autosar.e2e`` so that ``cantools.autosar.apply_profile2_crc`` / ``check_profile2_crc``
protect and check those messages exactly as cantools implements AUTOSAR E2E profile 2.
"""

import functools
from importlib import resources
from pathlib import Path

import cantools
from cantools.database.can.formats.arxml.end_to_end_properties import AutosarEnd2EndProperties
from cantools.database.can.formats.arxml.message_specifics import AutosarMessageSpecifics

from ecuboost.errors import BusError

BOOST_REQUEST = "BoostRequest"
OPERATING_POINT = "OperatingPoint"
WASTEGATE_CMD = "WastegateCmd"
ENGINE_SENSORS = "EngineSensors"
ACTUATOR_STATE = "ActuatorState"
PLANT_AUX = "PlantAux"
ECU_STATUS = "EcuStatus"
ECU_TERMS = "EcuTerms"

CRC_SIGNAL = "CRC"
COUNTER_SIGNAL = "Counter"
E2E_SIGNALS = (CRC_SIGNAL, COUNTER_SIGNAL)


def default_dbc_path() -> Path:
    """Return the path of the DBC shipped with the package."""
    return Path(str(resources.files("ecuboost") / "data" / "ecuboost.dbc"))


def _attribute(message, name, default=None):
    """Return the value of DBC attribute ``name`` of ``message`` or ``default``."""
    attribute = message.dbc.attributes.get(name) if message.dbc is not None else None
    return default if attribute is None else attribute.value


def _attach_e2e(message, path) -> None:
    """Fill ``message.autosar.e2e`` from its E2EProfile / E2EDataIDList attributes (profile 2 only)."""
    profile = _attribute(message, "E2EProfile", "")
    if not profile:
        return
    if profile != "P02":
        raise BusError(f"{path}: message {message.name}: E2EProfile {profile!r} is not supported, only 'P02'")
    try:
        data_ids = [int(text, 0) for text in _attribute(message, "E2EDataIDList", "").split()]
    except ValueError:
        raise BusError(f"{path}: message {message.name}: E2EDataIDList is not a list of integers") from None
    if len(data_ids) != 16 or not all(0 <= d <= 255 for d in data_ids):
        raise BusError(f"{path}: message {message.name}: E2EDataIDList needs 16 data IDs in 0..255")
    names = [s.name for s in message.signals]
    crc, counter = (message.get_signal_by_name(n) if n in names else None for n in E2E_SIGNALS)
    if crc is None or counter is None or (crc.start, crc.length, counter.start, counter.length) != (0, 8, 8, 4):
        raise BusError(f"{path}: message {message.name}: profile 2 needs CRC at bits 0..7 and Counter at 8..11")
    e2e = AutosarEnd2EndProperties()
    e2e.category = "PROFILE_02"
    e2e.data_ids = data_ids
    e2e.payload_length = message.length
    specifics = AutosarMessageSpecifics()
    specifics._e2e = e2e
    message.autosar = specifics


@functools.lru_cache(maxsize=4)
def load_database(path=None):
    """Load the bus DBC (default: the packaged one) with cantools and attach its E2E settings."""
    path = Path(path) if path is not None else default_dbc_path()
    try:
        db = cantools.database.load_file(str(path), database_format="dbc")
    except FileNotFoundError:
        raise BusError(f"{path}: no such DBC file") from None
    except (cantools.database.UnsupportedDatabaseFormatError, ValueError) as exc:
        raise BusError(f"{path}: cannot load DBC: {exc}") from exc
    for message in db.messages:
        _attach_e2e(message, path)
    return db


def is_e2e_protected(message) -> bool:
    """Tell whether cantools ``message`` carries an E2E profile 2 header."""
    return message.autosar is not None and message.autosar.e2e is not None


def cycle_time_s(message) -> float:
    """Return the GenMsgCycleTime of cantools ``message`` in s."""
    if not message.cycle_time:
        raise BusError(f"DBC message {message.name} has no GenMsgCycleTime")
    return message.cycle_time / 1000.0
