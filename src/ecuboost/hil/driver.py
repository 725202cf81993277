"""The test driver as a bus peer: boost requests and engine operating points from a scenario.

``profile(t)`` returns ``{"p_ref": kPa, "N": rpm, "throttle": %}`` for time t (s). BoostRequest
and OperatingPoint go out at their DBC cycle times and at once when their value changes.
"""

from ecuboost.can.database import BOOST_REQUEST, OPERATING_POINT, cycle_time_s
from ecuboost.hil.peer import Peer


class DriverPeer(Peer):
    """Send the scenario's reference and operating point; receives nothing."""

    period_s = 0.01

    def __init__(self, link, codec, profile, sim_clock=False):
        super().__init__(link, codec, sim_clock)
        self.profile = profile
        self._cycle = {name: cycle_time_s(codec.db.get_message_by_name(name))
                       for name in (BOOST_REQUEST, OPERATING_POINT)}
        self._last = {}

    def _due(self, name, values, t) -> bool:
        """Tell whether message ``name`` must go out at t (s): first time, changed, or cycle elapsed."""
        last = self._last.get(name)
        return last is None or last[1] != values or t - last[0] >= self._cycle[name] - 1e-9

    def _offer(self, name, values, t) -> None:
        """Send message ``name`` with ``values`` at t (s) if it is due."""
        if self._due(name, values, t):
            self.send(name, self.codec[name].saturate(values), t)
            self._last[name] = (t, values)

    def on_tick(self, t, late_s) -> None:
        """Send the reference (kPa) and operating point (rpm, %) of the scenario at t (s) when due."""
        point = self.profile(t)
        self._offer(BOOST_REQUEST, {"p_ref": point["p_ref"]}, t)
        self._offer(OPERATING_POINT, {"N_req": point["N"], "throttle_req": point["throttle"]}, t)
