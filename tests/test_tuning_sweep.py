"""Parallel case runs: in-process, process pool and a Dask LocalCluster give the same results in order."""

import pytest

from ecuboost.tuning.sweep import LOCAL, grid, run_cases


def _work(case):
    """A picklable case function: a small deterministic computation."""
    return {"N": case["N"], "lam": case["lam"], "value": case["N"] * case["lam"] ** 2}


CASES = grid(N=[2000.0, 3000.0, 4000.0], lam=[0.5, 1.3])


def test_grid_is_the_product_in_order():
    assert len(CASES) == 6 and CASES[0] == {"N": 2000.0, "lam": 0.5} and CASES[1] == {"N": 2000.0, "lam": 1.3}


def test_process_pool_matches_in_process():
    assert run_cases(_work, CASES, workers=2) == run_cases(_work, CASES, workers=1)


def test_dask_local_cluster_matches_in_process():
    pytest.importorskip("dask.distributed")
    assert run_cases(_work, CASES, workers=2, scheduler=LOCAL) == [_work(c) for c in CASES]


def test_dask_scheduler_address():
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        assert run_cases(_work, CASES, scheduler=cluster.scheduler_address) == [_work(c) for c in CASES]
