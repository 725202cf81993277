"""Bumpless recovery from a bus timeout: the ECU peer holds the PID memory through a sensor dropout."""

import pytest

from ecuboost.calibration import load_calibration
from ecuboost.hil.driver import DriverPeer
from ecuboost.hil.ecu import MODE_CLOSED_LOOP, MODE_FAILSAFE, EcuPeer
from ecuboost.hil.lockstep import close_lockstep, new_virtual_channel, run_lockstep, virtual_link
from ecuboost.hil.peer import Peer
from ecuboost.hil.signals import bus_map

GAP = (0.60, 0.65)
"""The sensor dropout (s): 50 ms, longer than the ECU's 30 ms sensor timeout."""


class Sensors(Peer):
    """EngineSensors every 10 ms with p_ic(t) (kPa), silent during GAP."""

    period_s = 0.01

    def __init__(self, link, signal_map, p_ic):
        super().__init__(link, signal_map, sim_clock=True)
        self.p_ic = p_ic

    def on_tick(self, t, late_s):
        if not GAP[0] <= t < GAP[1]:
            self.send("EngineSensors", {"p_ic": self.p_ic(t), "N": 3000, "throttle": 100.0, "p_amb": 100.0,
                                        "CmdEcho": 0}, t)


def _ticks(p_ic):
    """Run the ECU against a 155 kPa request and ``p_ic(t)``; return (mode, duty %, terms) of each tick."""
    channel = new_virtual_channel()
    signal_map = bus_map()
    driver = DriverPeer(virtual_link(channel), signal_map, lambda t: {"p_ref": 155.0, "N": 3000, "throttle": 100.0},
                        sim_clock=True)
    sensors = Sensors(virtual_link(channel), signal_map, p_ic)
    ecu = EcuPeer(virtual_link(channel), signal_map, load_calibration(), sim_clock=True)
    ticks = {}
    peers = [driver, sensors, ecu]
    run_lockstep(peers, 1.0, after_step=lambda: ticks.setdefault(ecu.ticks, (ecu.mode, ecu.duty,
                                                                              dict(ecu.controller.terms))))
    close_lockstep(peers, 1.0)
    return [ticks[k] for k in sorted(ticks) if k > 0]


@pytest.mark.parametrize("after_kPa", [150.0, 152.0], ids=["same boost", "boost rose in the gap"])
def test_recovery_after_a_dropout_steps_the_duty_by_the_p_and_d_change_only(after_kPa):
    ticks = _ticks(lambda t: 150.0 if t < GAP[0] else after_kPa)
    modes = [m for m, _, _ in ticks]
    assert MODE_FAILSAFE in modes
    first_failsafe = modes.index(MODE_FAILSAFE)
    recovered = first_failsafe + modes[first_failsafe:].index(MODE_CLOSED_LOOP)
    _, u_before, before = ticks[first_failsafe - 1]
    _, u_after, after = ticks[recovered]
    assert before["I"] > 1.0  # 5 kPa below the request (inside the integrator band) for 0.6 s: an integral to lose
    integration_step = after["I"] - before["I"]
    assert 0.0 <= integration_step < 0.1 * before["I"]  # held through the gap: one tick's integration, no reset
    bound = abs(after["P"] - before["P"]) + abs(after["D"] - before["D"]) + integration_step
    assert abs(u_after - u_before) <= bound + 1e-9
    assert abs(u_after - u_before) < before["I"] / 2  # what a reset of the integral would have cost
