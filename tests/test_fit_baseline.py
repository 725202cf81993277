"""The black-box baseline: its discretisation against the analytic step response, its fit on a known process."""

import numpy as np
import pytest
from scipy.signal import lfilter

from ecuboost.analysis.loading import prepare
from ecuboost.fit.baseline import Baseline, band_edges, tustin
from ecuboost.tuning import model


def test_tustin_step_matches_the_second_order_step_response():
    dt, zeta, T = 0.001, 0.6, 0.25
    b, a = tustin(zeta, T, dt)
    t = np.arange(0, 3.0, dt)
    y = lfilter(b, a, np.ones(t.size))
    assert y == pytest.approx(model.step_response(t + dt / 2, 1.0, zeta, T), abs=2e-3)


def test_bands_join_until_each_holds_a_second():
    N = np.concatenate([np.full(100, 2500.0), np.full(3, 3500.0), np.full(100, 4500.0)])
    edges = band_edges(N, 20.0)
    assert len(edges) == 3 and edges[0] == 2000.0 and edges[-1] == 5000.0


def test_baseline_recovers_a_second_order_process_with_dead_time():
    rng = np.random.default_rng(4)
    fs = 50.0
    t = np.arange(0, 40.0, 1 / fs)
    u = 40.0 + 20.0 * (np.floor(t / 2.5) % 2)
    K, zeta, T, delay = 0.8, 0.7, 0.3, 0.1
    du = np.diff(np.concatenate([[u[0]], u]))
    y = 150.0 + sum(model.step_response(t - t[k], K, zeta, T, delay_s=delay, du=du[k]) for k in np.flatnonzero(du))
    data = prepare({"t": t, "N": np.full(t.size, 3000.0), "wg_dc": u, "p_ic": y + 0.1 * rng.standard_normal(t.size)},
                   "process")
    fitted = Baseline(data, data.valid).describe()[0]
    assert fitted["K"] == pytest.approx(K, rel=0.05)
    assert fitted["T"] == pytest.approx(T, rel=0.15)
    assert fitted["delay_s"] == pytest.approx(delay, abs=0.03)
