"""The plant simulator as a bus peer: steps ``ecuboost.plant.Plant`` at its internal rate.

The model advances in whole steps of its ``dt_s`` to the current time whenever the peer wakes:
every WAKE_S and on every frame it accepts. The newest valid ``WastegateCmd`` duty applies from the step at
which it arrived. ``EngineSensors`` is sent at once on each valid command (so it answers with
``CmdEcho`` = the command's counter); when no command came for ANSWER_SLACK cycle times it is sent
every cycle time on its own. ``ActuatorState`` and ``PlantAux`` go out at their cycle times.
Engine speed and throttle come from ``operating_point(t)`` if given, else from the newest valid
``OperatingPoint`` frame (holding ``N_rpm`` / ``throttle_pct`` until the first one arrives).
"""

from ecuboost.can.database import (
    ACTUATOR_STATE, ENGINE_SENSORS, OPERATING_POINT, PLANT_AUX, WASTEGATE_CMD, cycle_time_s,
)
from ecuboost.hil.peer import Peer
from ecuboost.can.validation import FrameValidator
from ecuboost.plant import Plant

PLANT_INPUTS = (WASTEGATE_CMD, OPERATING_POINT)
"""The messages the plant takes from the bus."""
SENSOR_SIGNALS = ("p_ic", "N", "throttle", "p_amb")
ACTUATOR_SIGNALS = ("p_wg", "wg_pos", "p_ac", "p_bc")
AUX_SIGNALS = ("p_im", "m_air", "w_tc", "T_amb")
WAKE_S = 0.01
"""Period (s) of the plant peer's own ticks (cyclic frames); its model still steps at its dt_s."""
ANSWER_SLACK = 1.5
"""Cycle times (EngineSensors) after a command answer before the plant sends sensors on its own."""


def settled_plant(params, p_amb_kPa, T_amb_K, dt_s, warmup_s, N_rpm, throttle_pct, duty_pct) -> Plant:
    """Return a Plant (step dt_s) run for warmup_s (s) at speed (rpm), throttle and duty (%) in ambient p, T."""
    plant = Plant(params, p_amb_kPa, T_amb_K, dt_s)
    plant.advance(max(warmup_s, dt_s), duty_pct, throttle_pct, N_rpm)
    return plant


class PlantPeer(Peer):
    """A Plant on the bus; its time advances in whole steps of ``plant.dt_s``."""

    def __init__(self, link, codec, plant, p_amb_kPa, T_amb_K, operating_point=None, N_rpm=2500.0,
                 throttle_pct=100.0, duty_pct=0.0, sim_clock=False, wake_s=WAKE_S):
        super().__init__(link, codec, sim_clock)
        self.plant = plant
        self.period_s = max(1, round(wake_s / plant.dt_s)) * plant.dt_s
        self.ambient = {"p_amb": p_amb_kPa, "T_amb": T_amb_K}
        self.operating_point = operating_point
        self.N_rpm = N_rpm
        self.throttle_pct = throttle_pct
        self.duty_pct = duty_pct
        self.validator = FrameValidator(codec, accept=PLANT_INPUTS)
        db = codec.db
        self._cycle = {n: cycle_time_s(db.get_message_by_name(n)) for n in (ENGINE_SENSORS, ACTUATOR_STATE, PLANT_AUX)}
        self._due = dict.fromkeys(self._cycle, 0.0)
        self.steps = 0
        self._echo = 0

    def on_frame(self, msg, t) -> None:
        """Take a valid WastegateCmd (duty %, answered with EngineSensors) or OperatingPoint (rpm, %)."""
        checked = self.validator.check(msg)
        if checked is None:
            return
        name, values = checked
        self._advance_to(t)
        if name == WASTEGATE_CMD:
            self.duty_pct = values["wg_dc"]
            self._echo = int(values["Counter"])
            self._send_sensors(t)
            self._due[ENGINE_SENSORS] = t + ANSWER_SLACK * self._cycle[ENGINE_SENSORS]
        else:
            self.N_rpm, self.throttle_pct = values["N_req"], values["throttle_req"]

    def _inputs(self, t):
        """Return (throttle %, N rpm) at t (s): from the scenario or the newest OperatingPoint."""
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
        """Advance the plant to t (s), then send the frames whose cycle has come."""
        self._advance_to(t)
        for name, send in ((ENGINE_SENSORS, self._send_sensors), (ACTUATOR_STATE, self._send_actuator),
                           (PLANT_AUX, self._send_aux)):
            if t >= self._due[name] - 1e-9:
                send(t)
                self._due[name] = self._next_due(self._due[name], self._cycle[name], t)

    @staticmethod
    def _next_due(due_s, cycle_s, t_s) -> float:
        """Return the first slot due_s + k·cycle_s (s) after t_s: cyclic frames stay on their grid."""
        while due_s <= t_s + 1e-9:
            due_s += cycle_s
        return due_s

    def _signals(self, names) -> dict:
        """Return the plant outputs ``names`` in schema units (ambient and inputs included)."""
        out = {**self.plant.outputs(), **self.ambient, "N": self.N_rpm, "throttle": self.throttle_pct}
        return {n: float(out[n]) for n in names}

    def _emit(self, name, values, t) -> None:
        """Send message ``name`` with ``values`` clipped into the DBC ranges, as a sensor saturates."""
        self.send(name, self.codec[name].saturate(values), t)

    def _send_sensors(self, t) -> None:
        """Send EngineSensors: p_ic, p_amb (kPa), N (rpm), throttle (%), and the command echo."""
        self._emit(ENGINE_SENSORS, {**self._signals(SENSOR_SIGNALS), "CmdEcho": self._echo}, t)

    def _send_actuator(self, t) -> None:
        """Send ActuatorState: p_wg, p_ac, p_bc (kPa), wg_pos (%)."""
        self._emit(ACTUATOR_STATE, self._signals(ACTUATOR_SIGNALS), t)

    def _send_aux(self, t) -> None:
        """Send PlantAux: p_im (kPa), m_air (kg/s), w_tc (rad/s), T_amb (K)."""
        self._emit(PLANT_AUX, self._signals(AUX_SIGNALS), t)

    def stats(self) -> dict:
        """Return plant steps, rejected frames and link counters."""
        return {"plant_steps": self.steps, "frames_rejected": self.validator.total_rejected,
                "rejected": dict(self.validator.rejected), **{f"link_{k}": v for k, v in self.link.stats().items()}}
