"""Several peers in one process over python-can's ``virtual`` bus, on simulated time (whole µs deadlines,
fixed tick order, every frame delivered before the next tick): deterministic.
"""

import uuid

from ecuboost.can.link import BusLink, open_bus
from ecuboost.hil.peer import Peer


def _deliver(peers) -> int:
    """Hand every pending frame to its peer (t = that peer's current time); return how many."""
    delivered = 0
    busy = True
    while busy:
        busy = False
        for peer, state in peers:
            msg = peer.link.recv(0.0)
            if msg is not None:
                peer.on_frame(msg, state["t"])
                delivered += 1
                busy = True
    return delivered


def run_lockstep(peers, duration_s, after_step=None, stop=None) -> float:
    """Tick ``peers`` (list order at equal times) to ``duration_s`` (s) or ``stop``; return the end time (s).

    ``after_step()`` runs once an instant's frames are delivered.
    """
    table = [(peer, {"k": 0, "us": int(round(peer.period_s * 1e6)), "t": 0.0}) for peer in peers]
    end_us = int(round(duration_s * 1e6))
    now_us = 0
    while now_us <= end_us:
        if stop is not None and stop.is_set():
            return table[0][1]["t"]
        for peer, state in table:
            state["t"] = now_us / 1e6
        for peer, state in table:
            if state["k"] * state["us"] == now_us:
                peer.on_tick(now_us / 1e6, 0.0)
                state["k"] += 1
                _deliver(table)
        if after_step is not None:
            after_step()
        now_us = min(state["k"] * state["us"] for _, state in table)
    return end_us / 1e6


def close_lockstep(peers, t) -> None:
    """Close ``peers`` last to first at t (s), delivering each one's parting frames."""
    still_open = list(peers)
    while still_open:
        still_open.pop().close(t)
        _deliver([(peer, {"t": t}) for peer in still_open])


def new_virtual_channel() -> str:
    """Return a fresh virtual channel name (ending in letters: log writers keep their channel number)."""
    return f"ecuboost-{uuid.uuid4().hex}-virtual"


def virtual_link(channel, logger=None) -> BusLink:
    """Return a BusLink on virtual ``channel`` that keeps frame timestamps."""
    return BusLink(lambda: open_bus("virtual", channel, preserve_timestamps=True), logger=logger)


class Recorder(Peer):
    """A silent peer whose link logs every frame on the bus (give it a python-can Logger)."""

    period_s = 1.0
