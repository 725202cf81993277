"""What every bus peer shares: its link, the signal map (codec inside), one E2E counter per message it sends."""

import threading
import time

from ecuboost.can.codec import PayloadPacker
from ecuboost.hil.timing import InputCounts


class FramePlan:
    """One message a peer sends every cycle, laid out once: the bytes of ``Peer.send_quantities``, reused frame."""

    def __init__(self, signal_map, name):
        """Lay out message ``name``; ``self.quantities`` is the order its values come in."""
        self.name = name
        self.quantities = signal_map.quantities_in(name)
        bindings = [signal_map.bindings[q] for q in self.quantities]
        signals = [b.signal for b in bindings]
        codec = signal_map.codec[name]
        self.e2e = codec.e2e
        self.general = any(b.mux for b in bindings) or len(set(signals)) != len(signals)
        self._units = tuple((b.offset, b.scale) for b in bindings)
        self.packer = None
        if not self.general:
            every = signal_map.encode_groups(name, dict.fromkeys(self.quantities, 0.0))[0]
            self.packer = PayloadPacker(codec, signals, {s: v for s, v in every.items() if s not in signals})
        self.frame = signal_map.codec.frame(name, bytes(codec.length))

    def payload(self, quantities, counter) -> bytes:
        """Return the payload carrying ``quantities`` (own units) with E2E ``counter``."""
        return self.packer.pack([(q - offset) / scale for q, (offset, scale) in zip(quantities, self._units)], counter)


class Peer:
    """Send DBC messages by name; subclasses implement ``on_frame(msg, t)`` and ``on_tick(t, late_s)``.

    ``spin_s``: time (s) before a deadline the runner polls instead of sleeping.
    """

    period_s = 0.01
    spin_s = 0.0

    def __init__(self, link, signal_map, sim_clock=False):
        """Frames stamped time.time(), or simulated t (s) with ``sim_clock``; no map: sends nothing."""
        self.link = link
        self.signal_map = signal_map
        self.codec = signal_map.codec if signal_map is not None else None
        self.sim_clock = sim_clock
        self.input = InputCounts()
        self._counters = {}

    def _next_counter(self, name) -> int:
        """Return the next E2E counter (0..15) of ``name`` and remember it."""
        counter = (self._counters.get(name, -1) + 1) & 0xF
        self._counters[name] = counter
        return counter

    def send(self, name, values, t) -> bool:
        """Encode message ``name`` from ``values`` (E2E header if protected) and send it at t (s)."""
        codec = self.codec[name]
        if codec.e2e:
            payload = codec.encode_protected(values, self._next_counter(name))
        else:
            payload = codec.encode(values)
        msg = self.codec.frame(name, payload, t if self.sim_clock else time.time())
        return self.link.send(msg)

    def send_quantities(self, name, quantities, t) -> bool:
        """Send message ``name`` carrying mapped ``quantities`` (own units) at t (s); True if all went."""
        sent = True
        for values in self.signal_map.encode_groups(name, quantities):
            sent = self.send(name, values, t) and sent
        return sent

    def send_planned(self, plan, quantities, t) -> bool:
        """Send ``plan``'s message carrying ``quantities`` (own units) at t (s)."""
        if plan.general:
            return self.send_quantities(plan.name, dict(zip(plan.quantities, quantities)), t)
        frame = plan.frame
        frame.data[:] = plan.payload(quantities, self._next_counter(plan.name) if plan.e2e else 0)
        frame.timestamp = t if self.sim_clock else time.time()
        return self.link.send(frame)

    def hand_over(self) -> None:
        """Let the peer thread the frame just sent woke run at once (tens of µs per hop between threads).

        Only under SCHED_FIFO: otherwise a zero sleep may give away a time slice.
        """
        if self.input.realtime.get("rt_scheduler") == "SCHED_FIFO" and threading.active_count() > 1:
            time.sleep(0)

    def last_counter(self, name) -> int:
        """Return the E2E counter of the last ``name`` frame sent (-1 before the first)."""
        return self._counters.get(name, -1)

    def on_frame(self, msg, t) -> None:
        """Handle one received frame at time t (s)."""

    def on_tick(self, t, late_s) -> None:
        """Do the periodic work due at time t (s); ``late_s`` is how late the call came (s)."""

    def close(self, t) -> None:
        """Send whatever the peer owes the bus when it stops at time t (s), then close the link."""
        self.link.close()
