"""Which coordinates a record identifies, their regularised least-squares fit, and their intervals.

With whitened sensitivities J and prior z ~ N(0, diag(prior_std^2)), a coordinate is identified when its
posterior std is at most IDENTIFIED_SHARE of its prior one. The kept coordinates are nuisance in the
fitted ones' "consider" covariance C = M^-1 (P_s + c A'A + A'B S_u B'A) M^-1, M = A'A + P_s
(A, B: sensitivities to fitted and kept coordinates; S_u: kept prior covariance; c: variance factor).
"""

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares
from scipy.stats import chi2

from ecuboost.fit import parameters

IDENTIFIED_SHARE = 1.0 / 3.0
"""Posterior over prior standard deviation below which a coordinate counts as identified."""
STARTS = 3
"""Least-squares starts: the lowest-cost screened points."""
START_EVALUATIONS = 15
"""Residual evaluations of each start's local fit (each a simulation)."""
MAX_EVALUATIONS = 80
"""Residual evaluations the best start's fit continues with until it converges."""
SCREENED = 24
"""Points (one simulation each) the starts are chosen from (``screened``)."""
Z95 = 1.959964


@dataclass
class Estimate:
    """Fitted coordinates ``z`` (kept ones 0), fitted indices, covariance and the fit's state."""

    z: np.ndarray
    selected: tuple
    cov: np.ndarray
    converged: bool
    message: str
    cost: float
    starts: list

    def std(self):
        """Std (z units) of each fitted coordinate."""
        return np.sqrt(np.maximum(np.diag(self.cov), 0.0))

    def correlation(self):
        """Correlation matrix of the fitted coordinates."""
        s = self.std()
        return self.cov / np.outer(np.where(s > 0, s, 1.0), np.where(s > 0, s, 1.0))


def posterior_share(J):
    """Posterior over prior std of every coordinate."""
    prior = parameters.prior_std()
    H = J.T @ J + np.diag(1.0 / prior ** 2)
    return np.sqrt(np.diag(np.linalg.inv(H))) / prior


def identified(J):
    """Identified coordinates (posterior_share <= IDENTIFIED_SHARE), best first."""
    share = posterior_share(J)
    return tuple(int(i) for i in np.argsort(share, kind="stable") if share[i] <= IDENTIFIED_SHARE)


def variance_factor(r, n_fitted):
    """Variance factor c >= 1: reduced chi-square times (1+rho)/(1-rho), rho the lag-1 autocorrelation."""
    dof = max(r.size - n_fitted, 1)
    chi2 = float(r @ r) / dof
    centred = r - r.mean()
    rho = float(centred[1:] @ centred[:-1] / max(centred @ centred, 1e-300)) if r.size > 2 else 0.0
    rho = min(max(rho, 0.0), 0.95)
    return max(chi2, 1.0) * (1.0 + rho) / (1.0 - rho)


def consider_covariance(J, selected, c):
    """Consider covariance (z units) of the coordinates ``selected``."""
    prior = parameters.prior_std()
    kept = [i for i in range(J.shape[1]) if i not in selected]
    A, B = J[:, list(selected)], J[:, kept]
    P_s = np.diag(1.0 / prior[list(selected)] ** 2)
    M_inv = np.linalg.inv(A.T @ A + P_s)
    AB = A.T @ B
    inner = P_s + c * (A.T @ A) + AB @ np.diag(prior[kept] ** 2) @ AB.T
    return M_inv @ inner @ M_inv


class Problem:
    """Regularised least squares of the coordinates ``selected``."""

    def __init__(self, drive, selected, mask, sigma):
        """``sigma``: noise per output (signal units)."""
        self.drive, self.selected, self.mask, self.sigma = drive, tuple(selected), mask, sigma
        self.prior = parameters.prior_std()[list(selected)]
        self.last = (None, None)

    def full(self, x):
        """All coordinates, the fitted ones at x."""
        z = np.zeros(len(parameters.CANDIDATES))
        z[list(self.selected)] = x
        return z

    def residual(self, x):
        """Whitened data residual, then the prior's pull x / prior_std."""
        r = self.drive.residual(self.full(x), self.mask, self.sigma)
        self.last = (np.array(x), r)
        return np.concatenate([r, x / self.prior])

    def jacobian(self, x):
        """Finite-difference Jacobian at x."""
        at = self.last[1] if self.last[0] is not None and np.array_equal(self.last[0], x) else None
        _, J = self.drive.jacobian(self.full(x), self.mask, self.sigma, self.selected, at)
        return np.vstack([J, np.diag(1.0 / self.prior)])

    def solve(self, x0, evaluations):
        """One bounded trust-region run from x0."""
        lower, upper = (b[list(self.selected)] for b in parameters.bounds(self.drive.base))
        x0 = np.clip(x0, lower + 1e-9, upper - 1e-9)
        return least_squares(self.residual, x0, jac=self.jacobian, bounds=(lower, upper), x_scale=self.prior,
                             max_nfev=evaluations, xtol=1e-4, ftol=1e-6, gtol=1e-8)


def screened(problem, count, seed=0):
    """The ``count`` lowest-cost of SCREENED points: the start model, then seeded prior draws."""
    lower, upper = (b[list(problem.selected)] for b in parameters.bounds(problem.drive.base))
    rng = np.random.default_rng(seed)
    points = [np.zeros(len(problem.selected))]
    points += [np.clip(problem.prior * rng.standard_normal(len(problem.selected)), lower, upper)
               for _ in range(SCREENED - 1)]
    costs = [float(np.sum(problem.residual(x) ** 2)) for x in points]
    return [points[k] for k in np.argsort(costs)[:count]]


def fit(drive, selected, mask, sigma, count=STARTS, first=None, evaluations=None) -> Estimate:
    """Fit ``selected`` from ``count`` screened starts (or ``first``), the best continued to MAX_EVALUATIONS."""
    if not selected:
        return Estimate(np.zeros(len(parameters.CANDIDATES)), (), np.zeros((0, 0)), True, "nothing to fit", 0.0, [])
    problem = Problem(drive, selected, mask, sigma)
    points = [np.asarray(first)[list(selected)]] if first is not None else screened(problem, count)
    runs = []
    for x0 in points:
        sol = problem.solve(x0, evaluations or START_EVALUATIONS)
        runs.append((problem.full(sol.x), float(sol.cost), bool(sol.status > 0), str(sol.message)))
    best = min(runs, key=lambda run: run[1])
    if not best[2]:
        sol = problem.solve(best[0][list(selected)], MAX_EVALUATIONS)
        best = (problem.full(sol.x), float(sol.cost), bool(sol.status > 0), str(sol.message))
        runs.append(best)
    return Estimate(best[0], tuple(selected), np.zeros((len(selected),) * 2), best[2], best[3], best[1],
                    [{"z": run[0][list(selected)].tolist(), "cost": run[1], "converged": run[2]} for run in runs])


def widened(cov, z, runs, selected):
    """``cov`` widened to reach every run inside the best one's 95 % likelihood-ratio region."""
    best = min(run["cost"] for run in runs)
    limit = 0.5 * chi2.ppf(0.95, len(selected))
    reach = np.zeros(len(selected))
    for run in runs:
        if run["cost"] - best <= limit:
            reach = np.maximum(reach, np.abs(np.asarray(run["z"]) - np.asarray(z)[list(selected)]))
    std = np.sqrt(np.maximum(np.diag(cov), 0.0))
    scale = np.where(std > 0, np.maximum(std, reach / Z95) / np.where(std > 0, std, 1.0), 1.0)
    return cov * np.outer(scale, scale)


def with_intervals(estimate, drive, mask, sigma):
    """(``estimate`` with its consider covariance, J at the fitted point)."""
    columns = tuple(range(len(parameters.CANDIDATES)))
    r, J = drive.jacobian(estimate.z, mask, sigma, columns)
    if estimate.selected:
        cov = consider_covariance(J, estimate.selected, variance_factor(r, len(estimate.selected)))
        estimate.cov = widened(cov, estimate.z, estimate.starts, estimate.selected)
    return estimate, J
