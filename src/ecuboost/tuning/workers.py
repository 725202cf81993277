"""Worker processes that end with their parent: one pipe each, nothing shared, no helper threads.

Waiting on pipes and sentinels together lets a signal through at once and notices a dead worker.
Workers ignore SIGINT and get SIGTERM when the parent dies (Linux PR_SET_PDEATHSIG).
"""

import ctypes
import multiprocessing
import os
import signal
from multiprocessing.connection import wait

from ecuboost.errors import EcuboostError

PR_SET_PDEATHSIG = 1
"""Linux prctl option (linux/prctl.h): the signal a process gets when its parent dies."""
SIGNALS = {signal.SIGINT, signal.SIGTERM}
"""The signals that end a sweep: the parent's to handle, held back while a worker starts."""
TERMINATE_WAIT_S = 5.0
"""How long a worker is given to end after SIGTERM before it is killed (s)."""


class WorkerDied(EcuboostError):
    """A worker ended while it had work."""


def _die_with_parent(parent_pid) -> None:
    """Get SIGTERM when the parent ends; end now if it already has."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    except (OSError, AttributeError):
        pass  # not Linux: the parent's terminate() still ends the workers
    if os.getppid() != parent_pid:  # the parent died before the request took effect
        os._exit(0)


def _serve(connection, parent_pid) -> None:
    """Worker loop: "ready", then ("ok", results) or ("error", exception) per (fn, chunk) until None."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    _die_with_parent(parent_pid)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, SIGNALS)
    connection.send("ready")
    while True:
        try:
            job = connection.recv()
        except EOFError:
            return
        if job is None:
            return
        fn, chunk = job
        try:
            answer = ("ok", [fn(case) for case in chunk])
        except Exception as exc:  # handed to the parent, which raises it
            answer = ("error", exc)
        try:
            connection.send(answer)
        except Exception as exc:  # an unpicklable result or exception
            connection.send(("error", RuntimeError(f"a worker's answer could not be sent back: {exc!r}")))


class WorkerPool:
    """``workers`` processes running chunks of cases in order."""

    def __init__(self, workers):
        """Start the workers (SIGINT/SIGTERM held back meanwhile); return once each is ready."""
        self.processes, self.connections = [], []
        held = signal.pthread_sigmask(signal.SIG_BLOCK, SIGNALS)
        try:
            for _ in range(workers):
                parent_end, child_end = multiprocessing.Pipe()
                process = multiprocessing.Process(target=_serve, args=(child_end, os.getpid()), daemon=True)
                process.start()
                child_end.close()
                self.processes.append(process)
                self.connections.append(parent_end)
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, held)
        try:
            for worker in range(workers):
                self._answer(worker, "while starting", block=True)
        except BaseException:
            self.terminate()
            raise

    def map(self, fn, cases, chunksize=1):
        """``[fn(case) for case in cases]`` in chunks; any exception terminates the workers first."""
        try:
            return self._map(fn, list(cases), chunksize)
        except BaseException:
            self.terminate()
            raise

    def _map(self, fn, cases, chunksize):
        """:meth:`map` without the cleanup."""
        chunks = [cases[i:i + chunksize] for i in range(0, len(cases), chunksize)]
        results, pending, busy = [None] * len(chunks), list(range(len(chunks)))[::-1], {}
        idle = list(range(len(self.processes)))
        while pending or busy:
            while pending and idle:
                worker, chunk = idle.pop(), pending.pop()
                self.connections[worker].send((fn, chunks[chunk]))
                busy[worker] = chunk
            ready = wait([self.connections[w] for w in busy] + [self.processes[w].sentinel for w in busy])
            for worker in list(busy):
                if self.connections[worker] in ready or self.processes[worker].sentinel in ready:
                    kind, value = self._answer(worker, f"with {len(chunks[busy[worker]])} case(s) to compute")
                    if kind == "error":
                        raise value
                    results[busy.pop(worker)] = value
                    idle.append(worker)
        return [value for chunk in results for value in chunk]

    def _answer(self, worker, doing, block=False):
        """Next message of ``worker``; WorkerDied naming what it was ``doing`` if it ended."""
        try:
            if self.connections[worker].poll(None if block else 0):
                return self.connections[worker].recv()
        except EOFError:
            pass
        process = self.processes[worker]
        process.join(TERMINATE_WAIT_S)
        raise WorkerDied(f"sweep worker {process.pid} ended (exit code {process.exitcode}) {doing}")

    def close(self):
        """Stop the workers after their current work."""
        for connection in self.connections:
            try:
                connection.send(None)
            except OSError:
                pass  # that worker is gone already
        for process in self.processes:
            process.join()
        self._release()

    def terminate(self):
        """SIGTERM, SIGKILL after TERMINATE_WAIT_S, and wait."""
        for process in self.processes:
            if process.is_alive():
                process.terminate()
        for process in self.processes:
            process.join(TERMINATE_WAIT_S)
            if process.is_alive():
                process.kill()
                process.join()
        self._release()

    def alive(self):
        """Pids of the running workers."""
        return [process.pid for process in self.processes if process.is_alive()]

    def _release(self):
        """Close pipes and process handles."""
        for connection in self.connections:
            connection.close()
        for process in self.processes:
            process.close()
        self.processes, self.connections = [], []
