"""The plant peer over CAN as a real-time experiment rig (``ecuboost tune --plant bus``).

Sends wg_dc, N_req and throttle_req; keeps the newest valid p_ic.
"""

import time

import numpy as np

from ecuboost.can.link import BusLink, open_bus
from ecuboost.can.validation import FrameValidator
from ecuboost.hil.peer import Peer
from ecuboost.hil.signals import bus_map
from ecuboost.errors import BusError
from ecuboost.tuning.experiments import LOG_RATE_HZ

SENSOR_TIMEOUT_S = 0.5
"""No valid frame carrying p_ic for this long (s) stops the experiment."""


class BusRig(Peer):
    """Drive the plant peer: duty and operating point out, p_ic (kPa) in."""

    def __init__(self, interface, channel, *, throttle_pct=100.0, period_s=0.01, clock=time.monotonic, signal_map=None):
        """Open the bus (default ecuboost.dbc); frames go out every ``period_s`` (s)."""
        signal_map = signal_map or bus_map()
        super().__init__(BusLink(lambda: open_bus(interface, channel)), signal_map)
        self.sensor_message = signal_map.bindings["p_ic"].message
        self.validator = FrameValidator(self.codec, accept=(self.sensor_message,), known=signal_map.frame_ids)
        self.throttle_pct, self.period_s, self.clock = float(throttle_pct), float(period_s), clock
        self.p_ic_kPa, self.last_rx, self.time_s = float("nan"), None, 0.0

    def on_frame(self, msg, t) -> None:
        """Keep the p_ic (kPa) of a valid frame."""
        checked = self.validator.check(msg)
        values = self.signal_map.decode(*checked) if checked is not None else {}
        if "p_ic" in values:
            self.p_ic_kPa, self.last_rx = float(values["p_ic"]), t

    def _run(self, wg_dc_pct, N_rpm, duration_s, rate_hz):
        """Command duty (%) and speed (rpm) for ``duration_s`` (s) on drift-free deadlines."""
        t0 = self.clock()
        n_cycles = int(round(duration_s / self.period_s))
        n_samples = int(round(duration_s * rate_hz))
        samples = np.full(n_samples, np.nan)
        k = j = 0
        while k < n_cycles or j < n_samples:
            now = self.clock() - t0
            if now >= k * self.period_s and k < n_cycles:
                commands = {"wg_dc": float(wg_dc_pct), "N_req": float(N_rpm), "throttle_req": self.throttle_pct}
                for name in self.signal_map.messages_of(commands):
                    self.send_quantities(name, {q: commands[q] for q in self.signal_map.quantities_in(name) if q in commands}, now)
                k += 1
            while j < n_samples and now >= (j + 1) / rate_hz:
                samples[j] = self.p_ic_kPa
                j += 1
            msg = self.link.recv(max(min(k * self.period_s, (j + 1) / rate_hz) - now, 0.0))
            if msg is not None:
                self.on_frame(msg, self.clock() - t0 + self.time_s)
            if self._sensors_lost(self.clock() - t0):
                raise self._no_sensors()
        if self.last_rx is None:
            raise self._no_sensors()
        self.time_s += duration_s
        return samples

    def _sensors_lost(self, elapsed_s):
        """No valid p_ic for SENSOR_TIMEOUT_S."""
        if self.last_rx is None:
            return elapsed_s > SENSOR_TIMEOUT_S
        return self.time_s + elapsed_s - self.last_rx > SENSOR_TIMEOUT_S

    def _no_sensors(self):
        """BusError of a silent plant peer."""
        return BusError(f"no valid {self.sensor_message} frame for {SENSOR_TIMEOUT_S} s: is the plant peer running? "
                        f"(rejected: {self.validator.rejected})")

    def record(self, wg_dc_pct, N_rpm, duration_s, rate_hz=LOG_RATE_HZ):
        """(t_s, p_ic_kPa) sampled at ``rate_hz`` while holding duty and speed."""
        if self.last_rx is None:
            self._run(wg_dc_pct, N_rpm, SENSOR_TIMEOUT_S, rate_hz)
        start = self.time_s
        p = self._run(wg_dc_pct, N_rpm, duration_s, rate_hz)
        return start + np.arange(1, len(p) + 1) / rate_hz, p
