"""Fit the plant to records: check them, rank the candidates, fit the identified ones, judge held out."""

import sys
import threading
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.stats import chi2

from ecuboost.analysis import validation
from ecuboost.errors import DataFormatError
from ecuboost.fit import drive as driving
from ecuboost.fit import estimate, figures, parameters
from ecuboost.fit.baseline import Baseline

REQUIRED = ("N", "wg_dc", "p_ic")
"""Columns every fitted record needs (rpm, %, kPa)."""
MIN_SPREAD = {"wg_dc": 3.0, "N": 300.0, "throttle": 5.0}
"""Smallest 5..95 % range of an input (%, rpm, %) that counts as exciting the plant."""
MIN_RESPONSE = 10.0
"""Smallest 5..95 % range of p_ic, in multiples of its noise, that counts as a response."""
PROGRESS_AFTER_S = 2.0
"""A fit shows a progress bar on a terminal once it has run this long (s)."""


@dataclass
class FitResult:
    """A fitted plant: estimate, posterior shares, figures, scheme and notes."""

    data: object
    base: object
    estimate: object
    shares_nominal: np.ndarray
    shares_fit: np.ndarray
    figures: dict
    scheme: object
    verdicts: list
    baseline: list
    warnings: list = field(default_factory=list)
    seconds: float = 0.0
    simulations: int = 0

    @property
    def plant(self):
        """The fitted PlantParameters."""
        return self.base.with_overrides(parameters.overrides(self.base, self.estimate.z), "fit")


def check_record(data):
    """Raise DataFormatError naming the record and what it lacks."""
    for name in REQUIRED:
        if name not in data:
            raise DataFormatError(f"{data.source}: no {name!r} column: a fit needs {', '.join(REQUIRED)}")
    seconds = float(np.sum(~data.heldout_mask())) / data.fs_hz
    if seconds < validation.MIN_DURATION_S:
        raise DataFormatError(f"{data.source}: {seconds:.3g} s of data; a fit needs at least "
                              f"{validation.MIN_DURATION_S:g} s")


def spreads(data):
    """5..95 % ranges of duty (%), speed (rpm), throttle (%), p_ic (kPa)."""
    return {n: float(np.diff(np.percentile(data[n][data.valid], [5.0, 95.0]))[0])
            for n in ("wg_dc", "N", "throttle", "p_ic") if n in data}


def no_excitation(data, why="the record does not excite the plant"):
    """DataFormatError of a record that identifies nothing."""
    s = spreads(data)
    throttle = f", throttle {s['throttle']:.3g} %" if "throttle" in s else ""
    return DataFormatError(f"{data.source}: no parameter identified: {why} (5..95 % range of duty {s['wg_dc']:.3g} %, "
                           f"speed {s['N']:.4g} rpm{throttle}, p_ic {s['p_ic']:.3g} kPa)")


def check_excitation(data, noise_kPa):
    """Raise unless an input moves by MIN_SPREAD and p_ic by MIN_RESPONSE noise."""
    s = spreads(data)
    if not any(s.get(name, 0.0) >= least for name, least in MIN_SPREAD.items()):
        raise no_excitation(data, "neither duty, speed nor throttle moves")
    if s["p_ic"] < MIN_RESPONSE * noise_kPa:
        raise no_excitation(data, f"p_ic moves less than {MIN_RESPONSE:g} times its noise ({noise_kPa:.3g} kPa)")


class Ticker:
    """Counts simulations; a tqdm bar on a terminal after PROGRESS_AFTER_S."""

    def __init__(self):
        """Start the clock."""
        from tqdm import tqdm

        self.count = 0
        self.lock = threading.Lock()  # simulations of a Jacobian tick from two threads
        self.bar = tqdm(desc="fit", unit="simulation", delay=PROGRESS_AFTER_S, leave=False,
                        disable=not sys.stderr.isatty())

    def __call__(self):
        """One more simulation."""
        with self.lock:
            self.count += 1
            self.bar.update(1)

    def close(self):
        """Remove the bar."""
        self.bar.close()


def select_and_fit(drive, mask, sigma):
    """(estimate, posterior shares at start and fit): the identified coordinates, those the fit adds, ``grown``."""
    columns = tuple(range(len(parameters.CANDIDATES)))
    _, J0 = drive.jacobian(np.zeros(len(columns)), mask, sigma, columns)
    shares0 = estimate.posterior_share(J0)
    drive.set_fd_steps(shares0)
    selected = estimate.identified(J0)
    if not selected:
        return None, shares0, shares0
    result, J = estimate.with_intervals(estimate.fit(drive, selected, mask, sigma), drive, mask, sigma)
    more = tuple(i for i in estimate.identified(J) if i not in selected)
    if more:
        wider = estimate.fit(drive, selected + more, mask, sigma, count=1, first=result.z,
                             evaluations=estimate.MAX_EVALUATIONS)
        result, J = estimate.with_intervals(wider, drive, mask, sigma)
    result, J = grown(drive, mask, sigma, result, J, shares0)
    return result, shares0, estimate.posterior_share(J)


MISFIT = 2.0
"""Reduced chi-square of the fit above which the next-ranked coordinate is tried."""
MAX_GROWN = 3
"""Coordinates ``grown`` adds at most."""


def grown(drive, mask, sigma, result, J, shares0):
    """(estimate, J) with kept coordinates added by rank while chi-square > MISFIT, each passing a 95 % LR test."""
    for _ in range(MAX_GROWN):
        r = drive.residual(result.z, mask, sigma)
        kept = [i for i in np.argsort(shares0, kind="stable") if i not in result.selected and shares0[i] < 0.9]
        if float(r @ r) / max(r.size - len(result.selected), 1) <= MISFIT or not kept:
            break
        trial = estimate.fit(drive, result.selected + (int(kept[0]),), mask, sigma, count=1, first=result.z,
                             evaluations=estimate.MAX_EVALUATIONS)
        if 2.0 * (result.cost - trial.cost) <= chi2.ppf(0.95, 1):
            break
        result, J = estimate.with_intervals(trial, drive, mask, sigma)
    return result, J


def fit_records(data, base) -> FitResult:
    """Fit ``base`` to ``data`` (held-out records marked); DataFormatError for a record that identifies nothing."""
    start = time.perf_counter()
    check_record(data)
    warnings = [f"{data.source}: no {n!r} logged: held at {v:g}" for n, v in driving.DEFAULTS.items()
                if n in driving.missing_inputs(data)]
    outputs = driving.logged_outputs(data)
    sigma = driving.noise_levels(data, outputs)
    check_excitation(data, sigma["p_ic"])
    scheme = validation.choose(data)
    tick = Ticker()
    try:
        drive = driving.Drive(data, base, driving.fit_segments(data, scheme.fit), outputs, tick)
        mask = drive.judged() & scheme.fit
        result, shares0, shares = select_and_fit(drive, mask, sigma)
        if result is None:
            raise no_excitation(data)
        whole = driving.Drive(data, base, driving.record_segments(data), outputs, tick)
        nominal, fitted = whole.simulate(np.zeros(len(parameters.CANDIDATES))), whole.simulate(result.z)
        black = Baseline(data, scheme.fit)
        black_fit = black.predict()
        held, black_held = figures.heldout_predictions(data, base, scheme, result, sigma, outputs, fitted,
                                                       black_fit, drive.fd_step, tick)
        table = figures.output_figures(data, scheme, whole.judged(), nominal, fitted, held, black_fit, black_held)
    finally:
        tick.close()
    return FitResult(data, base, result, shares0, shares, table, scheme, figures.verdicts(table, sigma["p_ic"]),
                     black.describe(), warnings, time.perf_counter() - start, tick.count)
