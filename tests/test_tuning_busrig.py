"""The bus rig against the plant peer on python-can's virtual bus, in real time."""

import threading

import numpy as np
import pytest

from ecuboost.hil.lockstep import new_virtual_channel
from ecuboost.hil.plant import settled_plant
from ecuboost.hil.realtime import StopFlag
from ecuboost.hil.peerspec import BusEnd
from ecuboost.hil.serve import serve_plant
from ecuboost.hil.signals import bus_map
from ecuboost.errors import BusError
from ecuboost.plant import Conditions, load_plant_parameters
from ecuboost.tuning.busrig import BusRig


@pytest.fixture
def plant_peer():
    """A plant peer serving a fresh virtual channel from a thread; yields the channel name."""
    channel = new_virtual_channel()
    plant = settled_plant(load_plant_parameters(), Conditions(warmup_s=3.0), 4000.0, 100.0, 30.0)
    stop = StopFlag()
    thread = threading.Thread(target=serve_plant, args=(plant, bus_map(), BusEnd("virtual", channel)),
                              kwargs={"N_rpm": 4000.0, "duty_pct": 30.0, "stop": stop}, daemon=True)
    thread.start()
    yield channel
    stop.set()
    thread.join(5.0)


def test_duty_commands_move_the_boost_over_the_bus(plant_peer):
    rig = BusRig("virtual", plant_peer)
    try:
        t0, low = rig.record(30.0, 4000.0, 0.6)
        rig.record(70.0, 4000.0, 1.0)
        t1, high = rig.record(70.0, 4000.0, 0.5)
    finally:
        rig.close(rig.time_s)
    assert len(low) == 60 and not np.isnan(low).any()
    assert t1[0] - t0[0] == pytest.approx(1.6)
    assert np.mean(high) > np.mean(low) + 10.0  # more duty, more boost (K > 0 at 4000 rpm)


def test_no_plant_peer_is_a_bus_error():
    rig = BusRig("virtual", new_virtual_channel())
    try:
        with pytest.raises(BusError, match="no valid EngineSensors"):
            rig.record(30.0, 3000.0, 2.0)
    finally:
        rig.close(rig.time_s)
