"""Real-time scheduling for a peer's thread where allowed: SCHED_FIFO, locked memory, a 1 ns timer slack;
refusals are reported, and ``gc.freeze`` keeps collections shorter than a 1 kHz tick.
"""

import contextlib
import ctypes
import ctypes.util
import gc
import os
import threading

FIFO_PRIORITY = 40
"""SCHED_FIFO priority (1..99) of a peer thread: above every normal task, below the kernel's IRQ threads (50)."""
TIMER_SLACK_NS = 1
"""Timer slack (ns) of a peer thread: its sleeps end at their deadline, not up to 50 µs after it."""
PR_SET_TIMERSLACK, PR_GET_TIMERSLACK = 29, 30
MCL_CURRENT, MCL_FUTURE, MCL_ONFAULT = 1, 2, 4
"""Linux prctl(2) and mlockall(2) constants (not in Python's os module)."""
LOCK_FLAGS = MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT
"""Lock every page once it is touched, never page it out; without ONFAULT, mlockall would read in
every mapped library whole (about 550 MB for a peer process, against 200 MB it uses)."""

_lock = threading.Lock()
_locked_threads = 0


def _libc():
    """Return the C library, or None where there is none to load."""
    try:
        return ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
    except OSError:
        return None


def _fifo(priority):
    """Switch this thread to SCHED_FIFO at ``priority``; (undo, None) or (None, why not)."""
    if not hasattr(os, "sched_setscheduler"):
        return None, "SCHED_FIFO: not on this system"
    before = os.sched_getscheduler(0), os.sched_getparam(0)
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except OSError as exc:
        return None, f"SCHED_FIFO: {exc.strerror}"
    return lambda: os.sched_setscheduler(0, before[0], before[1]), None


def _memory_locked(libc):
    """Lock the process's memory as pages are touched; (undo, None) or (None, why not)."""
    global _locked_threads
    with _lock:
        if _locked_threads == 0 and (libc is None or libc.mlockall(LOCK_FLAGS) != 0):
            return None, "mlockall: " + (os.strerror(ctypes.get_errno()) if libc is not None else "no C library")
        _locked_threads += 1

    def undo():
        """Unlock the memory when the last real-time thread ends."""
        global _locked_threads
        with _lock:
            _locked_threads -= 1
            if _locked_threads == 0:
                libc.munlockall()

    return undo, None


def _timer_slack(libc):
    """Set this thread's timer slack to TIMER_SLACK_NS; (undo, None) or (None, why not)."""
    if libc is None:
        return None, "timer slack: no C library"
    before = libc.prctl(PR_GET_TIMERSLACK, 0, 0, 0, 0)
    if before < 0 or libc.prctl(PR_SET_TIMERSLACK, TIMER_SLACK_NS, 0, 0, 0) != 0:
        return None, "timer slack: " + os.strerror(ctypes.get_errno())
    return lambda: libc.prctl(PR_SET_TIMERSLACK, before, 0, 0, 0), None


@contextlib.contextmanager
def realtime_thread(wanted=True):
    """Within the block run this thread real-time if ``wanted`` and allowed; yield the ``rt_*`` grants."""
    granted = {"rt_scheduler": "SCHED_OTHER", "rt_priority": 0, "rt_memory_locked": False,
               "rt_timer_slack_ns": None, "rt_refused": None if wanted else "not asked"}
    if not wanted:
        yield granted
        return
    gc.freeze()
    libc = _libc()
    undos, refused = [], []
    for part, grant in ((lambda: _fifo(FIFO_PRIORITY), {"rt_scheduler": "SCHED_FIFO", "rt_priority": FIFO_PRIORITY}),
                        (lambda: _memory_locked(libc), {"rt_memory_locked": True}),
                        (lambda: _timer_slack(libc), {"rt_timer_slack_ns": TIMER_SLACK_NS})):
        undo, why = part()
        if undo is None:
            refused.append(why)
        else:
            undos.append(undo)
            granted.update(grant)
    granted["rt_refused"] = "; ".join(refused) or None
    try:
        yield granted
    finally:
        for undo in reversed(undos):
            undo()
