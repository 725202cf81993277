"""The plant peer over CAN as an experiment rig (``ecuboost tune --plant bus``), in real time.

The rig takes the ECU's and the test driver's place on the bus: every cycle it sends the
``WastegateCmd`` duty and the ``OperatingPoint`` speed and throttle (E2E protected, through the
bus package's codec and peer), and it keeps the newest valid ``EngineSensors`` p_ic, checked by
the bus package's validator. Run the plant peer first: ``ecuboost plant --interface … --channel …``.
"""

import time

import numpy as np

from ecuboost.can.codec import Codec
from ecuboost.can.database import ENGINE_SENSORS, OPERATING_POINT, WASTEGATE_CMD, load_database
from ecuboost.can.link import BusLink, open_bus
from ecuboost.hil.peer import Peer
from ecuboost.can.validation import FrameValidator
from ecuboost.errors import BusError
from ecuboost.tuning.experiments import LOG_RATE_HZ

SENSOR_TIMEOUT_S = 0.5
"""No valid EngineSensors frame for this long (s) stops the experiment."""


class BusRig(Peer):
    """Drive the plant peer on ``interface``/``channel``: duty and operating point out, p_ic (kPa) in."""

    def __init__(self, interface, channel, throttle_pct=100.0, period_s=0.01, clock=time.monotonic):
        """Open the bus; frames go out every ``period_s`` (s) while holding or recording."""
        codec = Codec(load_database())
        super().__init__(BusLink(lambda: open_bus(interface, channel)), codec)
        self.validator = FrameValidator(codec, accept=(ENGINE_SENSORS,))
        self.throttle_pct, self.period_s, self.clock = float(throttle_pct), float(period_s), clock
        self.p_ic_kPa, self.last_rx, self.time_s = float("nan"), None, 0.0

    def on_frame(self, msg, t) -> None:
        """Keep the p_ic (kPa) of a valid EngineSensors frame."""
        checked = self.validator.check(msg)
        if checked is not None:
            self.p_ic_kPa, self.last_rx = float(checked[1]["p_ic"]), t

    def _run(self, wg_dc_pct, N_rpm, duration_s, rate_hz):
        """Command duty (%) and speed (rpm) for ``duration_s`` (s) on drift-free deadlines; p_ic (kPa) every 1/rate_hz s."""
        t0 = self.clock()
        n_cycles = int(round(duration_s / self.period_s))
        n_samples = int(round(duration_s * rate_hz))
        samples = np.full(n_samples, np.nan)
        k = j = 0
        while k < n_cycles or j < n_samples:
            now = self.clock() - t0
            if now >= k * self.period_s and k < n_cycles:
                self.send(WASTEGATE_CMD, {"wg_dc": float(wg_dc_pct)}, now)
                self.send(OPERATING_POINT, {"N_req": float(N_rpm), "throttle_req": self.throttle_pct}, now)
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
        """Tell whether no valid EngineSensors frame came for SENSOR_TIMEOUT_S, ``elapsed_s`` (s) into a run."""
        if self.last_rx is None:
            return elapsed_s > SENSOR_TIMEOUT_S
        return self.time_s + elapsed_s - self.last_rx > SENSOR_TIMEOUT_S

    def _no_sensors(self):
        """The BusError for a plant peer that does not answer."""
        return BusError(f"no valid {ENGINE_SENSORS} frame for {SENSOR_TIMEOUT_S} s: is the plant peer running? "
                        f"(rejected: {self.validator.rejected})")

    def record(self, wg_dc_pct, N_rpm, duration_s, rate_hz=LOG_RATE_HZ):
        """Hold and sample p_ic (kPa) at ``rate_hz``; return (t_s, p_ic_kPa) arrays (first waits for the plant)."""
        if self.last_rx is None:
            self._run(wg_dc_pct, N_rpm, SENSOR_TIMEOUT_S, rate_hz)
        start = self.time_s
        p = self._run(wg_dc_pct, N_rpm, duration_s, rate_hz)
        return start + np.arange(1, len(p) + 1) / rate_hz, p
