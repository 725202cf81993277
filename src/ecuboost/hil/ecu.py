"""The ECU as a bus peer: runs the controller tick every Ts on the newest valid sensor frame.

Each tick sends ``WastegateCmd``; ``EcuStatus`` and ``EcuTerms`` go out at their DBC cycle times.
Fail-safe duty (calibration ``protection.failsafe_duty``) is sent, and the controller memory reset,
while no valid ``EngineSensors`` frame came for ``sensor_timeout_s`` or no valid ``BoostRequest``
for ``request_timeout_s``; closed loop resumes bumplessly when valid frames return.
Round-trip latency: ``EngineSensors.CmdEcho`` names the command the plant answered; the time from
sending that command to receiving the answer is one sample.
"""

import time

from ecuboost.can.database import (
    BOOST_REQUEST, ECU_STATUS, ECU_TERMS, ENGINE_SENSORS, WASTEGATE_CMD, cycle_time_s,
)
from ecuboost.hil.peer import Peer
from ecuboost.hil.timing import TickStats, latency_summary
from ecuboost.can.validation import FrameValidator
from ecuboost.controller import Controller

MODE_INIT, MODE_CLOSED_LOOP, MODE_FAILSAFE, MODE_SHUTDOWN = 0, 1, 2, 3

FAULT_SENSOR_TIMEOUT = 1 << 8
FAULT_REQUEST_TIMEOUT = 1 << 9
FAULT_FRAME_REJECTED = 1 << 10
FAULT_BUS_ERROR = 1 << 11
FAULT_DEADLINE_MISS = 1 << 12
"""Bus-side fault bits of EcuStatus.ecu_faults; bits 0-7 are the controller's FAULT_* flags."""

SAT_CODE = {-1: 1, 0: 0, 1: 2}
"""Controller saturation (-1 low, 0, +1 high) -> EcuStatus.sat value."""


def compile_controller(cal) -> None:
    """Run one tick on a throw-away controller so compilation happens before the first deadline."""
    Controller(cal).step(float(cal.r_valid_kPa[0]), float(cal.y_valid_kPa[0]), float(cal.N_valid_rpm[0]))


class EcuPeer(Peer):
    """Controller tick on the bus; ``stats()`` gives timing, latency, rejections and mode counts."""

    def __init__(self, link, codec, cal, sim_clock=False, sensor_timeout_cycles=3, request_timeout_cycles=3):
        super().__init__(link, codec, sim_clock)
        self.cal = cal
        self.period_s = cal.Ts
        self.controller = Controller(cal)
        compile_controller(cal)
        self.validator = FrameValidator(codec, accept=(ENGINE_SENSORS, BOOST_REQUEST))
        db = codec.db
        self.sensor_timeout_s = sensor_timeout_cycles * cycle_time_s(db.get_message_by_name(ENGINE_SENSORS))
        self.request_timeout_s = request_timeout_cycles * cycle_time_s(db.get_message_by_name(BOOST_REQUEST))
        self._status_every = max(1, round(cycle_time_s(db.get_message_by_name(ECU_STATUS)) / cal.Ts))
        self._terms_every = max(1, round(cycle_time_s(db.get_message_by_name(ECU_TERMS)) / cal.Ts))
        self.timing = TickStats(cal.Ts)
        self.sensors = None
        self.t_sensors = None
        self.p_ref = None
        self.t_ref = None
        self.mode = MODE_INIT
        self.faults = 0
        self.duty = cal.failsafe_duty
        self.ticks = 0
        self.failsafe_ticks = 0
        self.latency_s = []
        self._sent_at = {}
        self._events = 0
        self._seen_rejected = 0
        self._seen_bus_errors = 0

    def on_frame(self, msg, t) -> None:
        """Take a received frame: validate it, keep the newest valid sensors / reference, time echoes."""
        received_at = time.perf_counter()
        checked = self.validator.check(msg)
        if checked is None:
            return
        name, values = checked
        if name == ENGINE_SENSORS:
            self.sensors, self.t_sensors = values, t
            sent_at = self._sent_at.pop(int(values["CmdEcho"]), None)
            if sent_at is not None:
                self.latency_s.append(received_at - sent_at)
        else:
            self.p_ref, self.t_ref = values["p_ref"], t

    def _fresh(self, t_frame, t, timeout_s) -> bool:
        """Tell whether a frame received at ``t_frame`` (s, or None) is still fresh at t (s)."""
        return t_frame is not None and t - t_frame <= timeout_s

    def _input_faults(self, t) -> int:
        """Return the sensor / request timeout bits at time t (s)."""
        faults = 0
        if not self._fresh(self.t_sensors, t, self.sensor_timeout_s):
            faults |= FAULT_SENSOR_TIMEOUT
        if not self._fresh(self.t_ref, t, self.request_timeout_s):
            faults |= FAULT_REQUEST_TIMEOUT
        return faults

    def _event_faults(self, late_s) -> int:
        """Return the bits for rejections, bus errors and deadline misses since the last tick."""
        faults = 0
        if self.validator.total_rejected != self._seen_rejected:
            faults |= FAULT_FRAME_REJECTED
        if self.link.bus_errors + self.link.error_frames != self._seen_bus_errors:
            faults |= FAULT_BUS_ERROR
        if late_s >= self.period_s:
            faults |= FAULT_DEADLINE_MISS
        self._seen_rejected = self.validator.total_rejected
        self._seen_bus_errors = self.link.bus_errors + self.link.error_frames
        return faults

    def on_tick(self, t, late_s) -> None:
        """Run one controller tick at t (s): duty from the newest valid frames, or fail-safe; send."""
        self.timing.record(late_s)
        self.ticks += 1
        input_faults = self._input_faults(t)
        if input_faults:
            self.controller.reset()
            self.duty = self.cal.failsafe_duty
            controller_faults = 0
        else:
            s = self.sensors
            self.duty = self.controller.step(float(self.p_ref), float(s["p_ic"]), float(s["N"]))  # one compiled signature
            controller_faults = self.controller.terms["fault"]
        self.mode = MODE_FAILSAFE if input_faults or controller_faults else MODE_CLOSED_LOOP
        self.failsafe_ticks += self.mode == MODE_FAILSAFE
        # event bits stay set until the next status frame has reported them
        self._events |= self._event_faults(late_s)
        self.faults = input_faults | controller_faults | self._events
        self._send_command(t)
        if self.ticks % self._status_every == 0:
            self._send_status(t)
        if self.ticks % self._terms_every == 0:
            self._send_terms(t, input_faults)

    def _send_command(self, t) -> None:
        """Send the WastegateCmd with the current duty (%) and remember when, for the latency echo."""
        before = time.perf_counter()
        if self.send(WASTEGATE_CMD, {"wg_dc": self.duty}, t):
            self._sent_at[self.last_counter(WASTEGATE_CMD)] = before

    def _send_status(self, t) -> None:
        """Send EcuStatus: mode, fault bits, saturation, rejected frames and deadline misses."""
        terms = self.controller.terms
        self.send(ECU_STATUS, {
            "ecu_mode": self.mode, "ecu_faults": self.faults & 0xFFFF,
            "sat": SAT_CODE[terms["sat"]] if self.mode == MODE_CLOSED_LOOP else 0,
            "frames_rejected": min(self.validator.total_rejected, 4095),
            "deadline_misses": min(self.timing.deadline_misses, 4095),
        }, t)
        self._events = 0

    def _send_terms(self, t, input_faults) -> None:
        """Send EcuTerms: feedforward and P, I, D parts (%) of the last tick (zeros in fail-safe)."""
        terms = self.controller.terms
        names = ("u_ff", "P", "I", "D")
        values = {n: 0.0 if input_faults else terms[n] for n in names}
        self.send(ECU_TERMS, self.codec[ECU_TERMS].saturate(values), t)

    def close(self, t) -> None:
        """Send the fail-safe duty and a SHUTDOWN status, then close the link (flushing its log)."""
        self.duty = self.cal.failsafe_duty
        self.mode = MODE_SHUTDOWN
        self._send_command(t)
        self._send_status(t)
        super().close(t)

    def stats(self) -> dict:
        """Return timing, latency, rejection, mode and link counters of this ECU run."""
        return {
            **self.timing.summary(),
            **latency_summary(self.latency_s),
            "frames_rejected": self.validator.total_rejected,
            "rejected": dict(self.validator.rejected),
            "failsafe_ticks": self.failsafe_ticks,
            "Ts_s": self.period_s,
            **{f"link_{k}": v for k, v in self.link.stats().items()},
        }
