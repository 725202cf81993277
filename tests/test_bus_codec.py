"""DBC loading, the fast codec against cantools, and the E2E profile 2 header."""

import math
import random
import shutil
from pathlib import Path

import pytest
from cantools.autosar import compute_profile2_crc
from cantools.database.conversion import IdentityConversion, LinearConversion, LinearIntegerConversion

from ecuboost.can.codec import Codec
from ecuboost.can.database import default_dbc_path, is_e2e_protected, load_database, native_map_path
from ecuboost.errors import BusError
from ecuboost.hil.signals import bus_map


@pytest.fixture(scope="module")
def db():
    return bus_map().db


def _crc8_h2f(data: bytes) -> int:
    """CRC-8H2F (poly 0x2F, init 0xFF, final xor 0xFF), bit by bit, as AUTOSAR E2E profile 2 specifies."""
    crc = 0xFF
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = ((crc << 1) ^ 0x2F) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc ^ 0xFF


def test_reference_crc_has_the_published_check_value():
    # CRC-8/AUTOSAR catalogue check value for "123456789"
    assert _crc8_h2f(b"123456789") == 0xDF


def test_packaged_dbc_is_the_repository_dbc():
    path = default_dbc_path()
    assert path.name == "ecuboost.dbc" and path.is_file()
    assert load_database().get_message_by_name("WastegateCmd").frame_id == 0x100


def test_e2e_only_where_the_map_names_a_profile():
    assert not any(is_e2e_protected(m) for m in load_database().messages)


def test_cycle_times_and_e2e_attributes(db):
    cycles = {m.name: m.cycle_time for m in db.messages}
    assert cycles == {"BoostRequest": 50, "OperatingPoint": 50, "WastegateCmd": 10, "EngineSensors": 10,
                      "ActuatorState": 20, "PlantAux": 20, "EcuStatus": 20, "EcuTerms": 20}
    protected = {m.name for m in db.messages if is_e2e_protected(m)}
    assert protected == {"BoostRequest", "OperatingPoint", "WastegateCmd", "EngineSensors", "EcuStatus"}


def _random_values(message, rng):
    """Random physical values on each signal's raw grid within its DBC range."""
    values = {}
    for s in message.signals:
        low = math.ceil(round((s.minimum - s.offset) / s.scale, 6))
        high = math.floor(round((s.maximum - s.offset) / s.scale, 6))
        raw = rng.randint(low, high)
        nudge = rng.uniform(-0.49, 0.49) if low < raw < high and rng.random() < 0.5 else 0.0
        values[s.name] = (raw + nudge) * s.scale + s.offset
    return values


def test_fast_codec_is_bit_exact_against_cantools(db):
    codec = Codec(db, fast=True)
    rng = random.Random(1234)
    for message in db.messages:
        mc = codec[message.name]
        assert mc.fast
        for _ in range(500):
            values = _random_values(message, rng)
            payload = mc.encode(values)
            assert payload == bytes(message.encode(values, strict=True)), (message.name, values)
            assert mc.decode(payload) == message.decode(payload, decode_choices=False)
            raw = bytes(rng.getrandbits(8) for _ in range(message.length))
            assert mc.decode(raw) == message.decode(raw, decode_choices=False)


def test_compiled_codec_is_bit_exact_on_the_foreign_dbcs_conversions():
    folder = Path(__file__).parent / "data" / "foreign"
    db = bus_map(str(folder / "student_ecu.dbc"), str(folder / "student_ecu_signals.toml")).db
    codec = Codec(db, fast=True)
    fast = [m for m in db.messages if codec[m.name].fast]
    kinds = {type(s.conversion) for m in fast for s in m.signals}
    assert {IdentityConversion, LinearConversion, LinearIntegerConversion} <= kinds
    rng = random.Random(26)
    for message in fast:
        mc = codec[message.name]
        for _ in range(500):
            values = _random_values(message, rng)
            payload = mc.encode(values)
            assert payload == bytes(message.encode(values, strict=True)), (message.name, values)
            raw = bytes(rng.getrandbits(8) for _ in range(message.length))
            assert mc.decode(raw) == message.decode(raw, decode_choices=False)


def test_cantools_path_gives_the_same_payloads(db):
    fast, slow = Codec(db, fast=True), Codec(db, fast=False)
    rng = random.Random(7)
    for message in db.messages:
        values = _random_values(message, rng)
        assert fast[message.name].encode(values) == slow[message.name].encode(values)


def test_e2e_header_matches_independent_crc(db):
    codec = Codec(db)
    mc = codec["WastegateCmd"]
    data_ids = [int(x, 16) for x in "10 21 32 43 54 65 76 87 98 A9 BA CB DC ED FE 0F".split()]
    for counter in range(16):
        payload = mc.encode_protected({"wg_dc": 37.5}, counter)
        assert payload[1] & 0xF == counter
        assert payload[0] == _crc8_h2f(payload[1:] + bytes([data_ids[counter]]))
        assert payload[0] == compute_profile2_crc(payload, db.get_message_by_name("WastegateCmd"))
        assert mc.crc_ok(payload)
        broken = bytearray(payload)
        broken[2] ^= 0x01
        assert not mc.crc_ok(bytes(broken))


@pytest.mark.parametrize("values, text", [
    ({"CRC": 0, "Counter": 0, "wg_dc": 100.5}, "wg_dc"),
    ({"CRC": 0, "Counter": 0, "wg_dc": float("nan")}, "wg_dc"),
    ({"CRC": 0, "Counter": 0}, "missing"),
])
def test_encode_refuses_bad_values_naming_message_and_signal(db, values, text):
    with pytest.raises(BusError, match=f"WastegateCmd.*{text}"):
        Codec(db)["WastegateCmd"].encode(values)


def test_saturate_clips_into_dbc_range(db):
    out = Codec(db)["EngineSensors"].saturate({"p_ic": 512.0, "p_amb": 10.0, "N": 2500})
    assert out == {"p_ic": 400, "p_amb": 50, "N": 2500}


def test_bad_dbc_files_are_reported(tmp_path):
    missing = tmp_path / "none.dbc"
    with pytest.raises(BusError, match="none.dbc"):
        load_database(missing)
    text = default_dbc_path().read_text()
    bad = tmp_path / "short_ids.dbc"
    bad.write_text(text.replace('"0x80 0x81 0x82 0x83 ', '"0x80 '))
    with pytest.raises(BusError, match="e2e.BoostRequest.*16 data IDs"):
        bus_map(bad, native_map_path())
    garbled = tmp_path / "garbled.dbc"
    shutil.copy(default_dbc_path(), garbled)
    garbled.write_text(text.replace("BO_ 128 BoostRequest: 4 DRIVER", "BO_ x BoostRequest 4"))
    with pytest.raises(BusError, match="garbled.dbc"):
        load_database(garbled)


def test_fast_e2e_header_is_bit_exact_against_cantools(db):
    rng = random.Random(99)
    fast, slow = Codec(db, fast=True), Codec(db, fast=False)
    for message in db.messages:
        if not is_e2e_protected(message):
            continue
        for _ in range(300):
            values = _random_values(message, rng)
            counter = rng.randrange(16)
            a = fast[message.name].encode_protected(values, counter)
            assert a == slow[message.name].encode_protected(values, counter)
            assert a[0] == compute_profile2_crc(a, message)
            noise = bytes([rng.getrandbits(8) for _ in range(message.length)])
            assert fast[message.name].crc_ok(noise) == slow[message.name].crc_ok(noise)
