"""Run many independent cases in parallel: in-process, a process pool, or a Dask cluster.

``run_cases(fn, cases, workers, scheduler)``: ``workers <= 1`` and no scheduler runs in this
process; ``workers > 1`` uses a :class:`ecuboost.tuning.workers.WorkerPool` (its workers end with
their parent, at once on an interrupt); ``scheduler = "local"`` starts a ``dask.distributed.LocalCluster`` with ``workers`` single-threaded worker
processes, any other scheduler string is the address of a running Dask scheduler. Results come back
in case order. ``fn`` and the cases must be picklable (module-level function, plain data).
"""

import itertools

from ecuboost.tuning.workers import WorkerPool

LOCAL = "local"
"""Scheduler value that starts a Dask LocalCluster."""


class Runner:
    """A pool of workers kept open across several maps: in-process, processes, or a Dask cluster (context manager)."""

    def __init__(self, workers=1, scheduler=None):
        """Choose the executor from ``workers`` and ``scheduler`` (see the module docstring); start it on enter."""
        self.workers, self.scheduler = workers, scheduler
        self._pool = self._client = self._cluster = None

    def __enter__(self):
        if self.scheduler:
            import logging

            from dask.distributed import Client, LocalCluster

            if self.scheduler == LOCAL:
                self._cluster = LocalCluster(n_workers=max(self.workers, 1), threads_per_worker=1, processes=True,
                                             dashboard_address=None, silence_logs=logging.CRITICAL)
                self._client = Client(self._cluster)
            else:
                self._client = Client(self.scheduler)
        elif self.workers > 1:
            self._pool = WorkerPool(self.workers)
        return self

    def map(self, fn, cases):
        """Return ``[fn(case) for case in cases]`` computed on this runner's workers, in case order."""
        cases = list(cases)
        if self._client is not None:
            return self._client.gather(self._client.map(fn, cases, pure=False))
        if self._pool is not None:
            return self._pool.map(fn, cases, chunksize=max(len(cases) // (4 * self.workers), 1))
        return [fn(case) for case in cases]

    def __exit__(self, kind, *_):
        """Close the cluster or pool; after an exception (an interrupt) terminate the workers and wait until they are gone."""
        for resource in (self._client, self._cluster):
            if resource is not None:
                resource.close()
        if self._pool is not None:
            if kind is None:
                self._pool.close()
            else:
                self._pool.terminate()
        return False


def run_cases(fn, cases, workers=1, scheduler=None):
    """Return ``[fn(case) for case in cases]``, computed in parallel as chosen by ``workers`` and ``scheduler``."""
    with Runner(workers, scheduler) as runner:
        return runner.map(fn, cases)


def grid(**axes):
    """All combinations of the given axes as dicts, e.g. grid(N=[2000, 3000], lam=[1.0, 1.3])."""
    names = list(axes)
    return [dict(zip(names, values)) for values in itertools.product(*(axes[n] for n in names))]
