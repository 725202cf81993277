"""Run independent cases in parallel, results in case order; ``fn`` and cases must pickle.

``workers <= 1``: in-process; ``workers > 1``: a WorkerPool; ``scheduler = "local"``: a Dask LocalCluster
of ``workers`` processes; any other scheduler: a Dask scheduler's address.
"""

import itertools

from ecuboost.tuning.workers import WorkerPool

LOCAL = "local"
"""Scheduler value that starts a Dask LocalCluster."""


class Runner:
    """Workers kept open across several maps (context manager)."""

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
        """``[fn(case) for case in cases]`` on the workers."""
        cases = list(cases)
        if self._client is not None:
            return self._client.gather(self._client.map(fn, cases, pure=False))
        if self._pool is not None:
            return self._pool.map(fn, cases, chunksize=max(len(cases) // (4 * self.workers), 1))
        return [fn(case) for case in cases]

    def __exit__(self, kind, *_):
        """Close the workers; after an exception terminate them and wait."""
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
    """``[fn(case) for case in cases]`` in parallel."""
    with Runner(workers, scheduler) as runner:
        return runner.map(fn, cases)


def grid(**axes):
    """All combinations of the axes as dicts, e.g. grid(N=[2000, 3000], lam=[1.0, 1.3])."""
    names = list(axes)
    return [dict(zip(names, values)) for values in itertools.product(*(axes[n] for n in names))]
