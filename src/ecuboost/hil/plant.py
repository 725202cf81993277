"""The plant simulator as a bus peer, advanced in whole steps of its dt_s whenever it wakes.

A valid wg_dc applies from its arrival step and is answered at once (cmd_echo: its E2E counter); after
ANSWER_SLACK cycles without one the sensors go out on their own. N and throttle: ``operating_point(t)``
or N_req / throttle_req.
"""

from ecuboost.can.validation import FrameValidator
from ecuboost.hil.peer import FramePlan, Peer
from ecuboost.hil.signals import PLANT, sent_by
from ecuboost.plant import OUTPUT_NAMES, Plant

PLANT_INPUTS = ("wg_dc", "N_req", "throttle_req")
"""The quantities the plant takes from the bus."""
WAKE_S = 0.01
"""Period (s) of the plant peer's own ticks (cyclic frames); its model still steps at its dt_s."""
ANSWER_SLACK = 1.5
"""Cycle times (sensor message) after a command answer before the plant sends sensors on its own."""
PEER_QUANTITIES = ("p_amb", "T_amb", "N", "throttle", "cmd_echo")
"""What the plant peer sends besides the model's outputs, in the order ``_known`` appends them."""


def settled_plant(params, conditions, N_rpm, throttle_pct, duty_pct) -> Plant:
    """Return a Plant in ``conditions`` after their warm-up (s) at N (rpm), throttle and duty (%)."""
    c = conditions
    plant = Plant(params, c.p_amb_kPa, c.T_amb_K, c.dt_s)
    plant.advance(max(c.warmup_s, c.dt_s), duty_pct, throttle_pct, N_rpm)
    return plant


class PlantPeer(Peer):
    """A Plant on the bus; its time advances in whole steps of ``plant.dt_s``."""

    def __init__(self, link, signal_map, plant, *, operating_point=None, N_rpm=2500.0, throttle_pct=100.0,
                 duty_pct=0.0, sim_clock=False, wake_s=WAKE_S):
        super().__init__(link, signal_map, sim_clock)
        self.plant = plant
        self.period_s = max(1, round(wake_s / plant.dt_s)) * plant.dt_s
        self.operating_point = operating_point
        self.N_rpm = N_rpm
        self.throttle_pct = throttle_pct
        self.duty_pct = duty_pct
        self.validator = FrameValidator(self.codec, accept=signal_map.messages_of(PLANT_INPUTS),
                                        known=signal_map.frame_ids)
        self.outputs = sent_by(signal_map, PLANT)
        self.sensor_message = signal_map.bindings["p_ic"].message
        self.command_message = signal_map.bindings["wg_dc"].message
        self._cycle = {n: signal_map.cycle_time_s(n) for n in signal_map.messages_of(self.outputs)}
        self._due = dict.fromkeys(self._cycle, 0.0)
        self._plans = {name: FramePlan(signal_map, name) for name in self._cycle}
        known = (*OUTPUT_NAMES, *PEER_QUANTITIES)
        self._places = {name: tuple(known.index(q) for q in plan.quantities) for name, plan in self._plans.items()}
        self.steps = 0
        self._echo = 0

    def on_frame(self, msg, t) -> None:
        """Take a valid command (wg_dc %, answered at once) or operating point (rpm, %)."""
        checked = self.validator.check(msg)
        if checked is None:
            return
        name, values = checked
        inputs = self.signal_map.decode(name, values)
        self._advance_to(t)
        self.N_rpm = inputs.get("N_req", self.N_rpm)
        self.throttle_pct = inputs.get("throttle_req", self.throttle_pct)
        if "wg_dc" in inputs:
            self.duty_pct = inputs["wg_dc"]
            if self.codec[name].e2e:
                self._echo = msg.data[1] & 0xF  # the profile 2 counter
            self._send(self.sensor_message, t)
            self.hand_over()
            self._due[self.sensor_message] = t + ANSWER_SLACK * self._cycle[self.sensor_message]

    def _inputs(self, t):
        """Return (throttle %, N rpm) at t (s): from the scenario or the newest operating point."""
        if self.operating_point is not None:
            point = self.operating_point(t)
            self.N_rpm, self.throttle_pct = point["N"], point["throttle"]
        return self.throttle_pct, self.N_rpm

    def _advance_to(self, t) -> None:
        """Advance the plant in whole steps of dt_s to time t (s) with the current inputs."""
        target = int(round(t / self.plant.dt_s))
        n = target - self.steps
        if n > 0:
            throttle, N = self._inputs(t)
            self.plant.advance(n * self.plant.dt_s, self.duty_pct, throttle, N)
            self.steps = target

    def on_tick(self, t, late_s) -> None:
        """Advance the plant to t (s), then send the messages whose cycle has come."""
        self._advance_to(t)
        for name, cycle in self._cycle.items():
            if t >= self._due[name] - 1e-9:
                self._send(name, t)
                self._due[name] = self._next_due(self._due[name], cycle, t)

    @staticmethod
    def _next_due(due_s, cycle_s, t_s) -> float:
        """Return the first slot due_s + k·cycle_s (s) after t_s."""
        while due_s <= t_s + 1e-9:
            due_s += cycle_s
        return due_s

    def _known(self) -> tuple:
        """Return every quantity the plant sends, OUTPUT_NAMES then PEER_QUANTITIES."""
        return (*self.plant.out.tolist(), self.plant.p_amb_kPa, self.plant.T_amb_K,
                float(self.N_rpm), float(self.throttle_pct), float(self._echo))

    def _send(self, name, t) -> None:
        """Send message ``name`` with the plant outputs it carries, clipped as a sensor saturates."""
        known = self._known()
        self.send_planned(self._plans[name], [known[i] for i in self._places[name]], t)

    def stats(self) -> dict:
        """Return plant steps, rejected and ignored frames, and link counters."""
        return {"plant_steps": self.steps, "frames_rejected": self.validator.total_rejected,
                "rejected": dict(self.validator.rejected), "frames_ignored": self.validator.ignored,
                **self.input.summary(),
                **{f"link_{k}": v for k, v in self.link.stats().items()}}
