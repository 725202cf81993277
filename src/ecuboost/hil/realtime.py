"""Run one peer in real time: ``on_tick`` at drift-free deadlines t0 + k·period (s) on time.monotonic.

Bus input per slot is bounded (``frame_budget``, LATE_FRAMES_MAX once due) and counted, so a flood cannot
take the tick's deadline; a tick late by whole periods skips to the current slot.
"""

import contextlib
import signal
import threading
import time

from ecuboost.hil.rtsched import realtime_thread
from ecuboost.hil.timing import missed_slots

FRAMES_PER_S_MAX = 20000
"""Bus input a peer handles at most (frames/s): more than a fully loaded 1 Mbit/s CAN bus carries."""
LATE_FRAMES_MAX = 4
"""Pending frames a peer still takes once a deadline has come, before its tick (a late peer's newest inputs)."""
LONGEST_WAIT_S = 0.1
"""Longest single wait (s) on the bus, so a stop request is seen within it."""


def frame_budget(period_s) -> int:
    """Return how many received frames a peer handles at most per slot of ``period_s`` (s)."""
    return max(1, int(period_s * FRAMES_PER_S_MAX))


class StopFlag:
    """Ends a real-time loop when set (by a signal or another thread); ``signum``: the signal, if one."""

    def __init__(self):
        self.event = threading.Event()
        self.signum = None

    def set(self, signum=None, _frame=None):
        """Ask the loop to stop (usable as a signal handler: the first signal is remembered)."""
        if signum is not None and self.signum is None:
            self.signum = signum
        self.event.set()

    def is_set(self) -> bool:
        """Tell whether the loop should stop."""
        return self.event.is_set()

    def wait(self, timeout_s) -> bool:
        """Wait up to ``timeout_s`` (s) for the flag; return whether it is set."""
        return self.event.wait(timeout_s)


@contextlib.contextmanager
def stopping_on_signals(stop: StopFlag):
    """Within the block SIGINT / SIGTERM set ``stop`` instead of interrupting."""
    if threading.current_thread() is not threading.main_thread():
        yield stop
        return
    previous = {s: signal.signal(s, stop.set) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield stop
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def take_input(peer, t0, deadline, *, budget, stop, clock, sleep) -> int:
    """Handle frames due before ``deadline`` (s on ``clock``), at most ``budget``; return how many
    (past the deadline at most LATE_FRAMES_MAX).
    """
    link, spin_s = peer.link, peer.spin_s
    handled = late = 0
    while handled < budget:
        if stop.is_set():
            return handled
        wait = deadline - clock()
        if wait <= 0:
            if late == LATE_FRAMES_MAX:
                peer.input.record_late_limited()
                return handled
            late += 1
        msg = link.recv(min(wait - spin_s, LONGEST_WAIT_S) if wait > spin_s else 0.0)
        if msg is not None:
            peer.on_frame(msg, clock() - t0)
            handled += 1
        elif wait <= 0:
            return handled
    peer.input.record_limited()
    sleep(max(0.0, deadline - clock()))
    return handled


def run_realtime(peer, stop: StopFlag, duration_s=None, *, clock=time.monotonic, on_started=None,
                 realtime=False, sleep=None) -> float:
    """Drive ``peer`` at its ``period_s`` until ``stop`` or ``duration_s`` (s); close it; return the run time (s).

    ``realtime``: ask for SCHED_FIFO and locked memory (``rtsched``).
    """
    sleep = stop.wait if sleep is None else sleep
    period = peer.period_s
    budget = frame_budget(period)
    with realtime_thread(realtime) as granted:
        peer.input.realtime = granted
        t0 = clock()
        k = 0
        try:
            while not stop.is_set() and (duration_s is None or k * period <= duration_s + 1e-9):
                deadline = t0 + k * period
                handled = take_input(peer, t0, deadline, budget=budget, stop=stop, clock=clock, sleep=sleep)
                peer.input.record_slot(handled)
                if stop.is_set():
                    break
                late = clock() - deadline
                k += missed_slots(late, period)
                if duration_s is not None and k * period > duration_s + 1e-9:
                    break
                peer.on_tick(k * period, late)
                if k == 0 and on_started is not None:
                    on_started()
                k += 1
        finally:
            peer.close(clock() - t0)
        return clock() - t0
