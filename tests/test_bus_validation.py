"""Receiver checks: every kind of bad frame is rejected, counted under its reason, and not returned."""

import can
import pytest
from cantools.autosar import apply_profile2_crc

from ecuboost.can.validation import FrameValidator
from ecuboost.hil.signals import bus_map


@pytest.fixture()
def codec():
    return bus_map().codec


def _sensors(codec, counter, **over):
    values = {"p_ic": 150.0, "N": 3000, "throttle": 100.0, "p_amb": 100.0, "CmdEcho": 0, **over}
    return codec.frame("EngineSensors", codec["EngineSensors"].encode_protected(values, counter))


def test_valid_frames_pass_with_physical_values(codec):
    v = FrameValidator(codec, accept=("EngineSensors",))
    name, values = v.check(_sensors(codec, 0))
    assert name == "EngineSensors"
    assert values["p_ic"] == pytest.approx(150.0) and values["N"] == 3000 and values["p_amb"] == 100.0
    assert v.total_rejected == 0


def test_each_bad_frame_is_rejected_under_its_reason(codec):
    v = FrameValidator(codec, accept=("EngineSensors",))
    assert v.check(_sensors(codec, 0)) is not None
    good = _sensors(codec, 1)
    bad_crc = bytearray(good.data)
    bad_crc[3] ^= 0x40
    cases = [
        ("bad_crc", can.Message(arbitration_id=0x110, is_extended_id=False, data=bytes(bad_crc))),
        ("wrong_dlc", can.Message(arbitration_id=0x110, is_extended_id=False, data=bytes(good.data[:7]))),
        ("extended_id", can.Message(arbitration_id=0x110, is_extended_id=True, data=bytes(good.data))),
        ("remote_frame", can.Message(arbitration_id=0x110, is_extended_id=False, is_remote_frame=True, dlc=8)),
        ("counter_repeat", _sensors(codec, 0)),
    ]
    for reason, msg in cases:
        before = v.rejected[reason]
        assert v.check(msg) is None, reason
        assert v.rejected[reason] == before + 1, reason
    assert v.check(good) is not None
    assert v.total_rejected == len(cases)


def test_out_of_range_values_are_rejected(codec):
    v = FrameValidator(codec, accept=("EngineSensors",))
    message = codec["EngineSensors"].message
    payload = message.encode({"CRC": 0, "Counter": 0, "CmdEcho": 0, "p_ic": 500.0, "N": 3000,
                              "throttle": 50.0, "p_amb": 100.0}, strict=False)  # DBC range of p_ic: 0..400
    frame = codec.frame("EngineSensors", bytes(apply_profile2_crc(payload, message)))
    assert v.check(frame) is None
    assert v.rejected["out_of_range"] == 1


def test_counter_jump_is_rejected_then_resynchronised(codec):
    v = FrameValidator(codec, accept=("EngineSensors",))
    assert v.check(_sensors(codec, 3)) is not None
    assert v.check(_sensors(codec, 6)) is None
    assert v.rejected["counter_jump"] == 1
    assert v.check(_sensors(codec, 7)) is not None
    assert v.check(_sensors(codec, 8)) is not None
    # wrap-around 15 -> 0 is a step of one
    for c in range(9, 16):
        assert v.check(_sensors(codec, c)) is not None
    assert v.check(_sensors(codec, 0)) is not None


def test_other_peers_messages_are_ignored_not_counted(codec):
    v = FrameValidator(codec, accept=("EngineSensors",))
    cmd = codec.frame("WastegateCmd", codec["WastegateCmd"].encode_protected({"wg_dc": 10.0}, 0))
    assert v.check(cmd) is None
    assert v.total_rejected == 0
