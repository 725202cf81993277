"""Run many independent cases in parallel: in-process, a process pool, or a Dask cluster.

``run_cases(fn, cases, workers, scheduler)``: ``workers <= 1`` and no scheduler runs in this
process; ``workers > 1`` uses a :class:`concurrent.futures.ProcessPoolExecutor`; ``scheduler =
"local"`` starts a ``dask.distributed.LocalCluster`` with ``workers`` single-threaded worker
processes, any other scheduler string is the address of a running Dask scheduler. Results come back
in case order. ``fn`` and the cases must be picklable (module-level function, plain data).
"""

import itertools
from concurrent.futures import ProcessPoolExecutor

LOCAL = "local"
"""Scheduler value that starts a Dask LocalCluster."""


def _dask_map(fn, cases, workers, scheduler):
    """Map ``fn`` over ``cases`` on a Dask cluster (a new LocalCluster or the scheduler at an address)."""
    from dask.distributed import Client, LocalCluster

    if scheduler == LOCAL:
        with LocalCluster(n_workers=max(workers, 1), threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster, Client(cluster) as client:
            return client.gather(client.map(fn, cases, pure=False))
    with Client(scheduler) as client:
        return client.gather(client.map(fn, cases, pure=False))


def run_cases(fn, cases, workers=1, scheduler=None):
    """Return ``[fn(case) for case in cases]``, computed in parallel as chosen by ``workers`` and ``scheduler``."""
    cases = list(cases)
    if scheduler:
        return _dask_map(fn, cases, workers, scheduler)
    if workers <= 1 or len(cases) <= 1:
        return [fn(case) for case in cases]
    with ProcessPoolExecutor(max_workers=workers) as pool:
        return list(pool.map(fn, cases, chunksize=max(len(cases) // (4 * workers), 1)))


def grid(**axes):
    """All combinations of the given axes as dicts, e.g. grid(N=[2000, 3000], lam=[1.0, 1.3])."""
    names = list(axes)
    return [dict(zip(names, values)) for values in itertools.product(*(axes[n] for n in names))]
