"""Run several peers in one process over python-can's ``virtual`` interface, on simulated time.

Deterministic: every peer's deadlines are whole microseconds, peers tick in a fixed order, and
after each tick all frames on the bus are delivered before anything else happens (the virtual
bus delivers synchronously). Frames carry the simulated time as timestamp.
"""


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


def run_lockstep(peers, duration_s, after_step=None) -> float:
    """Tick ``peers`` (in list order at equal times) up to ``duration_s`` (s); return the end time (s).

    ``after_step()`` is called whenever all frames of one instant have been delivered.
    """
    table = [(peer, {"k": 0, "us": int(round(peer.period_s * 1e6)), "t": 0.0}) for peer in peers]
    end_us = int(round(duration_s * 1e6))
    now_us = 0
    while now_us <= end_us:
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
