"""Preallocated frames: every message a peer sends carries, frame for frame, the bytes the general
encoder (signal map -> saturate -> cantools-checked codec -> E2E header) gives, on the shipped DBC
and on the foreign one, for values in range, beyond it (clipped) and not finite (refused alike)."""

import math
import random
from pathlib import Path

import pytest

from ecuboost.errors import BusError
from ecuboost.hil.peer import FramePlan, Peer
from ecuboost.hil.signals import bus_map

FOREIGN = Path(__file__).parent / "data" / "foreign"
MAPS = {"shipped": (None, None),
        "foreign": (str(FOREIGN / "student_ecu.dbc"), str(FOREIGN / "student_ecu_signals.toml"))}


class Capture:
    """A link that keeps copies of the frames sent."""

    def __init__(self):
        self.frames = []

    def send(self, msg):
        self.frames.append((msg.arbitration_id, bytes(msg.data), msg.dlc, msg.timestamp))
        return True


def _peers(signal_map):
    """Two peers on capturing links, one sending through plans, one through send_quantities."""
    return (Peer(Capture(), signal_map, sim_clock=True), Peer(Capture(), signal_map, sim_clock=True))


def _value(signal_map, quantity, rng):
    """A random quantity value (its own unit) across, and a fifth of the time beyond, its signal's range."""
    binding = signal_map.bindings[quantity]
    low, high = signal_map.codec[binding.message].ranges[binding.signal]
    low, high = max(low, -1e4), min(high, 1e4)
    span = high - low
    signal_value = rng.uniform(low - 0.2 * span, high + 0.2 * span) if rng.random() < 0.2 else rng.uniform(low, high)
    return binding.to_quantity(signal_value)


@pytest.mark.parametrize("which", sorted(MAPS))
def test_planned_frames_are_the_general_encoders_bytes(which):
    signal_map = bus_map(*MAPS[which])
    rng = random.Random(26)
    planned, general = _peers(signal_map)
    for name in signal_map.messages:
        plan = FramePlan(signal_map, name)
        for k in range(300):
            values = {q: _value(signal_map, q, rng) for q in plan.quantities}
            planned.send_planned(plan, [values[q] for q in plan.quantities], 0.001 * k)
            general.send_quantities(name, values, 0.001 * k)
    assert len(planned.link.frames) == len(general.link.frames) >= 300 * len(signal_map.messages)
    assert planned.link.frames == general.link.frames


def test_the_foreign_multiplexed_message_takes_the_general_path():
    signal_map = bus_map(*MAPS["foreign"])
    plans = [FramePlan(signal_map, name) for name in signal_map.messages]
    assert any(p.general for p in plans) and any(not p.general for p in plans)


def _sensor_values(p_ic):
    return {"p_ic": p_ic, "N": 3000.0, "throttle": 100.0, "p_amb": 100.0, "cmd_echo": 3.0}


def test_nan_is_refused_as_the_general_encoder_refuses_it():
    signal_map = bus_map()
    planned, general = _peers(signal_map)
    plan = FramePlan(signal_map, "EngineSensors")
    values = _sensor_values(math.nan)
    messages = []
    for send in (lambda: planned.send_planned(plan, [values[q] for q in plan.quantities], 0.0),
                 lambda: general.send_quantities("EngineSensors", values, 0.0)):
        with pytest.raises(BusError) as caught:
            send()
        messages.append(str(caught.value))
    assert messages[0] == messages[1] and "EngineSensors" in messages[0] and "p_ic" in messages[0]
    assert planned.link.frames == general.link.frames == []


@pytest.mark.parametrize("beyond", [math.inf, -math.inf, 1e300])
def test_infinite_values_are_clipped_like_a_saturating_sensor_by_both(beyond):
    signal_map = bus_map()
    planned, general = _peers(signal_map)
    plan = FramePlan(signal_map, "EngineSensors")
    values = _sensor_values(beyond)
    planned.send_planned(plan, [values[q] for q in plan.quantities], 0.0)
    general.send_quantities("EngineSensors", values, 0.0)
    p_ic = signal_map.codec["EngineSensors"].decode(planned.link.frames[0][1])["p_ic"]
    assert p_ic == pytest.approx(signal_map.codec["EngineSensors"].ranges["p_ic"][beyond > 0])
    assert planned.link.frames == general.link.frames
