"""The sweep's worker pool: case order, errors and dead workers raised, workers gone after an interrupt or the parent's death."""

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from ecuboost.tuning.workers import WorkerDied, WorkerPool


def _square(x):
    """A picklable case function."""
    return x * x


def _fail_on_three(x):
    """Raise for case 3."""
    if x == 3:
        raise ValueError("case 3 is bad")
    return x


def _die_on_two(x):
    """End the worker process abruptly on case 2."""
    if x == 2:
        os._exit(7)
    return x


def _gone(pid) -> bool:
    """Tell whether process ``pid`` no longer runs (absent or a zombie)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return True
    return state == "Z"


def _wait_until(condition, timeout_s=120.0):
    """Poll ``condition()`` until true or fail after ``timeout_s`` (a generous bound, not a timing assertion)."""
    end = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < end, "timed out"
        time.sleep(0.05)


def test_results_come_back_in_case_order_over_several_maps():
    pool = WorkerPool(2)
    try:
        assert pool.map(_square, range(23), chunksize=3) == [x * x for x in range(23)]
        assert pool.map(_square, [5, 6], chunksize=1) == [25, 36]
        assert pool.map(_square, []) == []
    finally:
        pool.close()
    assert pool.alive() == []


def test_a_case_error_is_raised_and_the_workers_are_ended():
    pool = WorkerPool(2)
    pids = pool.alive()
    with pytest.raises(ValueError, match="case 3 is bad"):
        pool.map(_fail_on_three, range(8))
    assert len(pids) == 2 and all(_gone(pid) for pid in pids)


def test_a_worker_that_dies_is_named_and_the_others_are_ended():
    pool = WorkerPool(2)
    pids = pool.alive()
    with pytest.raises(WorkerDied, match="exit code 7"):
        pool.map(_die_on_two, range(6))
    assert all(_gone(pid) for pid in pids)


SCRIPT = textwrap.dedent("""
    import sys, time
    from ecuboost.cli import main
    from ecuboost.tuning.sweep import Runner

    def forever(x):
        while True:
            time.sleep(1)

    def run():
        with Runner(2) as runner:
            print(" ".join(str(p) for p in runner._pool.alive()), flush=True)
            runner.map(forever, range(4))

    if sys.argv[1] == "interrupt":
        import signal
        from ecuboost.errors import Interrupted

        def handler(signum, frame):
            raise Interrupted(signum)

        signal.signal(signal.SIGTERM, handler)
        try:
            run()
        except Interrupted:
            print("interrupted", flush=True)
            sys.exit(143)
    else:
        run()
""")


def _start(mode):
    """Run SCRIPT in ``mode``; return the process and its workers' ids (its readiness line)."""
    process = subprocess.Popen([sys.executable, "-c", SCRIPT, mode], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True)
    workers = [int(p) for p in process.stdout.readline().split()]
    assert len(workers) == 2, process.communicate()
    return process, workers


def test_sigterm_while_workers_compute_ends_them_before_the_parent_exits():
    process, workers = _start("interrupt")
    process.send_signal(signal.SIGTERM)
    out, err = process.communicate(timeout=120)
    assert process.returncode == 143 and out.strip() == "interrupted" and not err, err
    assert all(_gone(pid) for pid in workers)  # already gone when the parent has exited: no waiting here


def test_workers_end_when_their_parent_is_killed():
    process, workers = _start("kill")  # the pool reports its workers once each is ready, so armed to die with it
    try:
        process.kill()
        process.wait(timeout=120)
        _wait_until(lambda: all(_gone(pid) for pid in workers))  # PR_SET_PDEATHSIG: the kernel sends them SIGTERM
    finally:
        for pid in workers:
            if not _gone(pid):
                os.kill(pid, signal.SIGKILL)  # leave no orphan behind when the test fails
        process.communicate(timeout=120)
