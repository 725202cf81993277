"""Identification and intervals on a linear problem whose answers are computed independently (Monte Carlo)."""

import numpy as np
import pytest

from ecuboost.fit import estimate, parameters

N_COORD = len(parameters.CANDIDATES)


def linear_problem(rng, n=400, informative=(0, 1, 2)):
    """Whitened sensitivities: informative coordinates strongly seen, the others hardly."""
    J = 0.002 * rng.standard_normal((n, N_COORD)) / parameters.prior_std()
    for i in informative:
        J[:, i] += rng.standard_normal(n) * 3.0 / parameters.prior_std()[i]
    return J


def test_identified_are_the_coordinates_the_data_shrink():
    J = linear_problem(np.random.default_rng(1))
    assert set(estimate.identified(J)) == {0, 1, 2}
    share = estimate.posterior_share(J)
    assert np.all(share[3:] > 0.9)


def test_consider_covariance_is_the_estimators_error_covariance():
    """Truth from the prior, noise N(0, c); the regularised fit of the identified coordinates with the others kept at
    0: the empirical covariance of its error matches the consider covariance."""
    rng = np.random.default_rng(2)
    J = linear_problem(rng, informative=(0, 1, 2, 3))
    J[:, 3] += 0.5 * J[:, 0]  # a correlated pair
    J[:, 5] += 0.3 * J[:, 1] / parameters.prior_std()[1] * parameters.prior_std()[5] * 2.0  # a kept one that leaks
    selected, c = (0, 1, 2, 3), 1.7
    prior = parameters.prior_std()
    A = J[:, list(selected)]
    M = A.T @ A + np.diag(1.0 / prior[list(selected)] ** 2)
    errors = []
    for _ in range(4000):
        z = prior * rng.standard_normal(N_COORD)
        y = J @ z + np.sqrt(c) * rng.standard_normal(J.shape[0])
        errors.append(np.linalg.solve(M, A.T @ y) - z[list(selected)])
    empirical = np.cov(np.array(errors).T)
    predicted = estimate.consider_covariance(J, selected, c)
    assert np.sqrt(np.diag(empirical)) == pytest.approx(np.sqrt(np.diag(predicted)), rel=0.06)


def test_variance_factor_of_white_and_correlated_residuals():
    rng = np.random.default_rng(3)
    white = rng.standard_normal(20000)
    assert estimate.variance_factor(white, 2) == pytest.approx(1.0, abs=0.05)
    rho = 0.6
    e = np.empty(20000)
    e[0] = 0.0
    for k in range(1, e.size):
        e[k] = rho * e[k - 1] + np.sqrt(1 - rho * rho) * rng.standard_normal()
    assert estimate.variance_factor(2.0 * e, 2) == pytest.approx(4.0 * (1 + rho) / (1 - rho), rel=0.1)


def test_starts_inside_the_likelihood_region_widen_the_interval():
    cov = np.diag([0.01, 0.04])  # std 0.1, 0.2
    z = np.zeros(N_COORD)
    z[[0, 4]] = [1.0, 2.0]
    runs = [{"z": [1.0, 2.0], "cost": 10.0},
            {"z": [1.5, 2.1], "cost": 11.0},   # 2 x 1.0 below chi2(0.95, 2) = 5.99: inside
            {"z": [3.0, 9.0], "cost": 14.0}]   # 2 x 4.0 beyond it: outside
    out = estimate.widened(cov, z, runs, (0, 4))
    assert np.sqrt(np.diag(out)) == pytest.approx([0.5 / estimate.Z95, 0.2])
