"""What every bus peer shares: its link, the signal map (codec inside), one E2E counter per message it sends."""

import time


class Peer:
    """Send DBC messages by name; subclasses implement ``on_frame(msg, t)`` and ``on_tick(t, late_s)``."""

    period_s = 0.01

    def __init__(self, link, signal_map, sim_clock=False):
        """Frames get time.time() stamps, or the simulated time t (s) when ``sim_clock`` is set; no map: sends nothing."""
        self.link = link
        self.signal_map = signal_map
        self.codec = signal_map.codec if signal_map is not None else None
        self.sim_clock = sim_clock
        self._counters = {}

    def send(self, name, values, t) -> bool:
        """Encode DBC message ``name`` from ``values`` (E2E header added if protected) and send it at t (s)."""
        codec = self.codec[name]
        if codec.e2e:
            counter = (self._counters.get(name, -1) + 1) & 0xF
            self._counters[name] = counter
            payload = codec.encode_protected(values, counter)
        else:
            payload = codec.encode(values)
        msg = self.codec.frame(name, payload, t if self.sim_clock else time.time())
        return self.link.send(msg)

    def send_quantities(self, name, quantities, t) -> bool:
        """Send message ``name`` carrying the mapped ``quantities`` (their own units) at t (s); True if all went."""
        sent = True
        for values in self.signal_map.encode_groups(name, quantities):
            sent = self.send(name, values, t) and sent
        return sent

    def last_counter(self, name) -> int:
        """Return the E2E counter of the last ``name`` frame this peer sent (-1 before the first)."""
        return self._counters.get(name, -1)

    def on_frame(self, msg, t) -> None:
        """Handle one received frame at time t (s)."""

    def on_tick(self, t, late_s) -> None:
        """Do the periodic work due at time t (s); ``late_s`` is how late the call came (s)."""

    def close(self, t) -> None:
        """Send whatever the peer owes the bus when it stops at time t (s), then close the link."""
        self.link.close()

