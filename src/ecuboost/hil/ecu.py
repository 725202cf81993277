"""The ECU as a bus peer: the controller tick every Ts on the newest valid p_ic, N and p_ref.

Inputs that time out give fail-safe duty with the PID memory and learned table held (bumpless return).
Latency: command sent to the sensor frame echoing its E2E counter.
"""

import time

from ecuboost.hil.peer import FramePlan, Peer
from ecuboost.hil.signals import ECU, sent_by
from ecuboost.hil.timing import TickStats, latency_summary
from ecuboost.hil.xcpecu import XcpEndpoint
from ecuboost.can.validation import FrameValidator
from ecuboost.controller import OUT_FAULT, Controller

MODE_INIT, MODE_CLOSED_LOOP, MODE_FAILSAFE, MODE_SHUTDOWN = 0, 1, 2, 3

FAULT_SENSOR_TIMEOUT = 1 << 8
FAULT_REQUEST_TIMEOUT = 1 << 9
FAULT_FRAME_REJECTED = 1 << 10
FAULT_BUS_ERROR = 1 << 11
FAULT_DEADLINE_MISS = 1 << 12
"""Bus-side fault bits of EcuStatus.ecu_faults; bits 0-7 are the controller's FAULT_* flags."""

SAT_CODE = {-1: 1, 0: 0, 1: 2}
"""Controller saturation (-1 low, 0, +1 high) -> the sat quantity on the bus."""
SENSORS = ("p_ic", "N")
ECU_INPUTS = ("p_ic", "N", "p_ref", "cmd_echo")
"""The quantities the ECU takes from the bus."""
DUTY_ONLY = ("wg_dc",)
"""A command message that carries the duty alone (the built-in DBC's): sent without building the outputs."""
TICK_SPIN_S = 0.0002
"""How long (s) before each tick deadline the real-time ECU polls the bus instead of sleeping."""


def compile_controller(cal) -> None:
    """Compile the tick for ``cal`` before the first deadline."""
    Controller(cal).step(float(cal.r_valid_kPa[0]), float(cal.y_valid_kPa[0]), float(cal.N_valid_rpm[0]))


class EcuPeer(Peer):
    """The controller tick on the bus; ``stats()``: timing, latency, rejections, mode counts."""

    spin_s = TICK_SPIN_S

    def __init__(self, link, signal_map, cal, *, sim_clock=False, sensor_timeout_cycles=3, request_timeout_cycles=3,
                 xcp_ids=None, learned=None):
        """``xcp_ids``: (master, slave) CAN IDs of an XCP slave, or None; ``learned``: table (%) to start from."""
        super().__init__(link, signal_map, sim_clock)
        self.cal = cal
        self.period_s = cal.Ts
        self.controller = Controller(cal, learned)
        compile_controller(cal)
        self.xcp = None if xcp_ids is None else XcpEndpoint(self.controller, *xcp_ids, on_change=self._recalibrated,
                                                            sim_clock=sim_clock)
        self.validator = FrameValidator(self.codec, accept=signal_map.messages_of(ECU_INPUTS),
                                        known=signal_map.frame_ids)
        self.timeouts_s = {q: (sensor_timeout_cycles if q in SENSORS else request_timeout_cycles)
                           * signal_map.cycle_time_s(signal_map.bindings[q].message) for q in (*SENSORS, "p_ref")}
        self.command_message = signal_map.bindings["wg_dc"].message
        self._every = {name: max(1, round(signal_map.cycle_time_s(name) / cal.Ts))
                       for name in signal_map.messages_of(sent_by(signal_map, ECU)) if name != self.command_message}
        self._echo = "cmd_echo" in signal_map and self.codec[self.command_message].e2e
        self._plans = {name: FramePlan(signal_map, name) for name in (self.command_message, *self._every)}
        self.status_message = signal_map.bindings["ecu_faults"].message if "ecu_faults" in signal_map else None
        self.timing = TickStats(cal.Ts)
        self.inputs = {}
        self.received_at = {}
        self.mode = MODE_INIT
        self.faults = 0
        self.duty = cal.failsafe_duty
        self.ticks = 0
        self.failsafe_ticks = 0
        self.latency_s = []
        self._sent_at = {}
        self._events = 0
        self._input_faults = FAULT_SENSOR_TIMEOUT | FAULT_REQUEST_TIMEOUT
        self._seen_rejected = 0
        self._seen_bus_errors = 0

    def on_frame(self, msg, t) -> None:
        """Validate a frame; keep the newest valid p_ic, N, p_ref; time command echoes."""
        received_at = time.perf_counter()
        if self.xcp is not None and self.xcp.handles(msg):
            for frame in self.xcp.command(msg, t):
                self.link.send(frame)
            return
        checked = self.validator.check(msg)
        if checked is None:
            return
        values = self.signal_map.decode(*checked)
        for quantity in ECU_INPUTS:
            if quantity in values:
                self.inputs[quantity], self.received_at[quantity] = values[quantity], t
        if self._echo and "cmd_echo" in values:
            sent_at = self._sent_at.pop(int(values["cmd_echo"]), None)
            if sent_at is not None:
                self.latency_s.append(received_at - sent_at)

    def _fresh(self, t_frame, t, timeout_s) -> bool:
        """Tell whether a frame received at ``t_frame`` (s, or None) is still fresh at t (s)."""
        return t_frame is not None and t - t_frame <= timeout_s

    def _timeouts(self, t) -> int:
        """Return the sensor / request timeout bits at time t (s)."""
        faults = 0
        if not all(self._fresh(self.received_at.get(q), t, self.timeouts_s[q]) for q in SENSORS):
            faults |= FAULT_SENSOR_TIMEOUT
        if not self._fresh(self.received_at.get("p_ref"), t, self.timeouts_s["p_ref"]):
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
        """Run one controller tick at t (s) on the newest valid inputs, or fail-safe; send."""
        self.timing.record(late_s)
        self.ticks += 1
        self._input_faults = self._timeouts(t)
        if self._input_faults:
            self.controller.hold()
            self.duty = self.cal.failsafe_duty
            controller_faults = 0
        else:
            i = self.inputs
            self.duty = self.controller.step(float(i["p_ref"]), float(i["p_ic"]), float(i["N"]))  # one compiled signature
            controller_faults = int(self.controller.out[OUT_FAULT])
        self.mode = MODE_FAILSAFE if self._input_faults or controller_faults else MODE_CLOSED_LOOP
        self.failsafe_ticks += self.mode == MODE_FAILSAFE
        # event bits stay set until the next status frame has reported them
        self._events |= self._event_faults(late_s)
        self.faults = self._input_faults | controller_faults | self._events
        self._send_command(t)
        if self.xcp is not None:
            for frame in self.xcp.tick(t):
                self.link.send(frame)
        for name, every in self._every.items():
            if self.ticks % every == 0:
                self._send_message(name, t)
        if self.status_message is None:
            self._events = 0

    def _recalibrated(self, cal) -> None:
        """Take ``cal``, written over XCP and already in the controller, as the ECU's calibration."""
        self.cal = cal

    def _outputs(self) -> dict:
        """Return every ECU quantity: duty, mode, faults, saturation, counters, terms."""
        terms = self.controller.terms
        return {
            "wg_dc": self.duty, "ecu_mode": self.mode, "ecu_faults": self.faults & 0xFFFF,
            "sat": SAT_CODE[terms["sat"]] if self.mode == MODE_CLOSED_LOOP else 0,
            "frames_rejected": self.validator.total_rejected, "deadline_misses": self.timing.deadline_misses,
            **{n: 0.0 if self._input_faults else terms[n] for n in ("u_ff", "P", "I", "D", "ff_learn")},
        }

    def _send_message(self, name, t) -> bool:
        """Send message ``name``; the status message clears the event bits."""
        plan = self._plans[name]
        if plan.quantities == DUTY_ONLY:
            values = (self.duty,)
        else:
            outputs = self._outputs()
            values = [outputs[q] for q in plan.quantities]
        sent = self.send_planned(plan, values, t)
        if name == self.status_message:
            self._events = 0
        return sent

    def _send_command(self, t) -> None:
        """Send the command with the current duty (%) and remember when, for the latency echo."""
        before = time.perf_counter()
        if self._send_message(self.command_message, t) and self._echo:
            self._sent_at[self.last_counter(self.command_message)] = before
        self.hand_over()

    def close(self, t) -> None:
        """Send the fail-safe duty and a SHUTDOWN status, then close the link."""
        self.duty = self.cal.failsafe_duty
        self.mode = MODE_SHUTDOWN
        self._send_command(t)
        if self.status_message is not None and self.status_message != self.command_message:
            self._send_message(self.status_message, t)
        super().close(t)

    def stats(self) -> dict:
        """Return timing, latency, rejection, mode and link counters of this ECU run."""
        return {
            **self.timing.summary(),
            **latency_summary(self.latency_s),
            **self.input.summary(),
            "frames_rejected": self.validator.total_rejected,
            "rejected": dict(self.validator.rejected),
            "frames_ignored": self.validator.ignored,
            "failsafe_ticks": self.failsafe_ticks,
            "Ts_s": self.period_s,
            **({f"xcp_{k}": v for k, v in self.xcp.slave.stats.items()} if self.xcp is not None else {}),
            **{f"link_{k}": v for k, v in self.link.stats().items()},
        }
