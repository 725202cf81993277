"""The test driver as a bus peer: boost requests and operating points from ``profile(t)``, sent at their
cycle times and at once on a change.
"""

from ecuboost.hil.peer import Peer
from ecuboost.hil.signals import DRIVER, sent_by

PROFILE_KEYS = {"p_ref": "p_ref", "N_req": "N", "throttle_req": "throttle"}
"""Driver quantity -> the scenario profile's key."""


class DriverPeer(Peer):
    """Send the scenario's reference and operating point; receives nothing."""

    period_s = 0.01

    def __init__(self, link, signal_map, profile, sim_clock=False):
        super().__init__(link, signal_map, sim_clock)
        self.profile = profile
        self._cycle = {name: signal_map.cycle_time_s(name)
                       for name in signal_map.messages_of(sent_by(signal_map, DRIVER))}
        self._last = {}

    def _due(self, name, values, t) -> bool:
        """Tell whether message ``name`` is due at t (s): first, changed, or its cycle elapsed."""
        last = self._last.get(name)
        return last is None or last[1] != values or t - last[0] >= self._cycle[name] - 1e-9

    def on_tick(self, t, late_s) -> None:
        """Send the scenario's reference (kPa) and operating point (rpm, %) at t (s) when due."""
        point = self.profile(t)
        for name in self._cycle:
            values = {q: point[PROFILE_KEYS[q]] for q in self.signal_map.quantities_in(name)}
            if self._due(name, values, t):
                self.send_quantities(name, values, t)
                self._last[name] = (t, values)
