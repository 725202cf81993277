"""Run one peer in real time: ``on_tick`` at drift-free deadlines t0 + k·period on time.monotonic.

Between deadlines the runner waits on the bus, so frames are handled as they arrive; a late peer
still takes every pending frame before its tick. A tick that
comes a whole period or more late moves on to the current slot, skipping those it overran (the
peer counts them as deadline misses from the lateness it is given); the schedule never drifts. SIGINT / SIGTERM end the loop; the peer's ``close`` then sends
what it owes (the ECU: fail-safe duty) and flushes its log.
"""

import contextlib
import signal
import threading
import time

from ecuboost.hil.timing import missed_slots


class StopFlag:
    """Set by a signal handler or another thread to end a real-time loop; ``signum`` names the signal, if one."""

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
    """Within the block, SIGINT and SIGTERM set ``stop`` instead of interrupting; the previous handlers return after.

    Outside the main thread (where Python takes no signals) the block runs unchanged.
    """
    if threading.current_thread() is not threading.main_thread():
        yield stop
        return
    previous = {s: signal.signal(s, stop.set) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield stop
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def run_realtime(peer, stop: StopFlag, duration_s=None, clock=time.monotonic, on_started=None) -> float:
    """Drive ``peer`` at its ``period_s`` until ``stop`` or ``duration_s`` (s); close it; return run time (s).

    ``on_started()`` is called once, after the first tick.
    """
    period = peer.period_s
    t0 = clock()
    k = 0
    try:
        while not stop.is_set() and (duration_s is None or k * period <= duration_s + 1e-9):
            deadline = t0 + k * period
            while not stop.is_set():
                wait = deadline - clock()
                msg = peer.link.recv(min(max(wait, 0.0), 0.1))
                if msg is not None:
                    peer.on_frame(msg, clock() - t0)
                elif wait <= 0:
                    break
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
