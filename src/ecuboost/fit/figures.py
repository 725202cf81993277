"""The fit's figures: RMS and bias per output of nominal and fit, training and held out, beside the baseline.

Held out: the ``--heldout`` records, the time split's third block, or each fold re-fitted on the others.
"""

import numpy as np

from ecuboost.fit import drive as driving
from ecuboost.fit import estimate
from ecuboost.fit.baseline import Baseline


def error_stats(predicted, measured, rows):
    """{rms, bias, samples} of predicted - measured (signal units) on ``rows``."""
    if not np.any(rows):
        return {"rms": None, "bias": None, "samples": 0}
    e = predicted[rows] - measured[rows]
    return {"rms": float(np.sqrt(np.mean(e * e))), "bias": float(np.mean(e)), "samples": int(np.sum(rows))}


FOLD_EVALUATIONS = 5
"""Residual evaluations of a fold's re-fit (it starts from the whole record's fit)."""


def heldout_predictions(data, base, scheme, result, sigma, outputs, fitted, black_fitted, steps, tick=None):
    """(plant outputs, baseline p_ic) held out; each fold re-fitted from ``result`` if ``scheme`` refits."""
    if not scheme.refit:
        return fitted, black_fitted
    plant = {name: np.full(len(data), np.nan) for name in outputs}
    black = np.full(len(data), np.nan)
    whole = driving.Drive(data, base, driving.record_segments(data), outputs, tick)
    for train, held in scheme.folds:
        part = driving.Drive(data, base, driving.fit_segments(data, train), outputs, tick)
        part.fd_step = steps
        refit = estimate.fit(part, result.selected, part.judged() & train, sigma, count=1, first=result.z,
                             evaluations=FOLD_EVALUATIONS)
        sim = whole.simulate(refit.z)
        for name in outputs:
            plant[name][held] = sim[name][held]
        black[held] = Baseline(data, train).predict()[held]
    return plant, black


def output_figures(data, scheme, judged, nominal, fitted, heldout, black_fitted, black_heldout):
    """{output: {nominal, fit_training, fit_heldout, nominal_heldout, baseline_training, baseline_heldout}} stats."""
    train = judged & scheme.fit
    held = judged & scheme.heldout
    out = {}
    for name in nominal:
        y = data[name]
        row = {"nominal_training": error_stats(nominal[name], y, train),
               "nominal_heldout": error_stats(nominal[name], y, held),
               "fit_training": error_stats(fitted[name], y, train),
               "fit_heldout": error_stats(heldout[name], y, held)}
        if name == "p_ic":
            row["baseline_training"] = error_stats(black_fitted, y, train)
            row["baseline_heldout"] = error_stats(black_heldout, y, held)
        out[name] = row
    return out


def verdicts(figures, noise_kPa):
    """Sentences on p_ic held out: the fit against nominal, baseline and noise floor (kPa)."""
    p = figures.get("p_ic", {})
    fit, nominal, black = (p.get(k, {}).get("rms") for k in ("fit_heldout", "nominal_heldout", "baseline_heldout"))
    if fit is None:
        return ["no held-out p_ic sample: the fit is judged on its training samples only"]
    lines = [f"p_ic held out: fit RMS {fit:.3g} kPa, nominal {nominal:.3g} kPa, black-box baseline "
             f"{black:.3g} kPa, noise floor {noise_kPa:.3g} kPa ({fit / noise_kPa:.2f}x)"]
    if black is not None and fit > black:
        lines.append(f"the fitted plant predicts held-out p_ic worse than the black-box baseline "
                     f"({fit:.3g} > {black:.3g} kPa RMS)")
    if nominal is not None and fit > nominal:
        lines.append(f"the fitted plant predicts held-out p_ic worse than the nominal model ({fit:.3g} > "
                     f"{nominal:.3g} kPa RMS)")
    return lines
