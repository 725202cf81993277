"""XCP on CAN for the ECU peer on a master and a slave CAN ID: DAQ on event channel 0 (the tick), calibration
writes applied between ticks, validation within COMMIT_SHARE of the period (then ERR_CMD_BUSY).
"""

import time

import can

from ecuboost.hil.xcp import XcpSlave
from ecuboost.hil.xcpmemory import EcuMemory

MASTER_ID = 0x700
SLAVE_ID = 0x701
IDENTIFICATION = "ecuboost boost ECU"
EVENT_NAME = "tick"
TIME_UNIT_1MS = 6
"""XCP event channel time unit code of 1 ms."""
COMMIT_SHARE = 0.2
"""Share of the tick period that validating calibration writes may take between two ticks."""


class XcpEndpoint:
    """One XCP slave on the bus for ``controller``; ``on_change(cal)`` gets each accepted calibration."""

    def __init__(self, controller, master_id=MASTER_ID, slave_id=SLAVE_ID, on_change=lambda cal: None,
                 sim_clock=False):
        self.master_id, self.slave_id, self.sim_clock = master_id, slave_id, sim_clock
        self.memory = EcuMemory(controller, on_change, (IDENTIFICATION, EVENT_NAME))
        identification, event_name = self.memory.text_places
        cycle_ms = max(1, min(255, round(controller.cal.Ts * 1000)))
        self.slave = XcpSlave(self.memory.memory, identification, [(*event_name, cycle_ms, TIME_UNIT_1MS)],
                              commit_budget_s=COMMIT_SHARE * controller.cal.Ts)

    def handles(self, msg) -> bool:
        """Tell whether ``msg`` is an XCP command to this slave."""
        return msg.arbitration_id == self.master_id and not msg.is_extended_id and not msg.is_remote_frame

    def _frames(self, payloads, t) -> list:
        """Return frames on the slave ID carrying ``payloads``, stamped t (s) or wall time."""
        stamp = t if self.sim_clock else time.time()
        return [can.Message(arbitration_id=self.slave_id, is_extended_id=False, data=p, timestamp=stamp)
                for p in payloads]

    def command(self, msg, t) -> list:
        """Return the response frames to command frame ``msg`` received at t (s)."""
        return self._frames(self.slave.command(bytes(msg.data), t), t)

    def tick(self, t) -> list:
        """Sample the terms of the tick just run at t (s); return the running DAQ lists' DTO frames."""
        self.memory.sample()
        self.slave.tick_started(t)
        return self._frames(self.slave.event(0), t)
