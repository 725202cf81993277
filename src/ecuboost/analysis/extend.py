"""Greedy model extension: per submodel, apply the best supported effect, refit, repeat until none is left.

Submodels run in data-flow order (pressure, position, boost) and share one model dict, so an effect
found on p_wg (e.g. its pulsation) also cleans the position submodel's input, and the boost submodel
simulates the plant with the actuator as extended.
"""

import copy
from dataclasses import dataclass

from ecuboost.analysis import compare, nominal
from ecuboost.analysis.effects import boost, feedforward, judge, position, pressure, pulsation

CATALOGUE = {
    "pressure": (pressure.transport_delay, pressure.actuator_hysteresis, pressure.pressure_map_shape,
                 pulsation.aliased_pulsation),
    "position": (position.position_dynamics, position.gain_error, position.parameter_drift,
                 pulsation.aliased_pulsation),
    "boost": (boost.sensor_bias, boost.sensor_lag, pulsation.aliased_pulsation),
    "feedforward": (feedforward.feedforward_error,),
}
"""Candidate effect functions tested on each submodel."""


@dataclass
class Analysis:
    """Outcome: submodels, nominal (free parameters fitted) and extended model dicts, findings, missing."""

    submodels: dict
    fitted: dict
    extended: dict
    findings: list
    missing: dict


def analyse(data, plant_params=None) -> Analysis:
    """Fit, test every catalogue effect, extend the model (from ``plant_params``, default the shipped file); return it."""
    subs, missing = compare.build(data, plant_params)
    params = nominal.nominal_model(plant_params)
    for sub in subs.values():
        params = sub.fit_free(params)
    fitted = dict(params)
    findings = []
    for name, sub in subs.items():
        sub.nominal = fitted
        params, found = _extend(sub, params, CATALOGUE[name])
        findings.extend(found)
    return Analysis(subs, fitted, params, findings, missing)


def _extend(sub, params, candidates):
    """Greedy forward selection of supported effects (single, else pairs) on one submodel; return (model, findings)."""
    remaining = list(candidates)
    accepted, last_round = [], []
    while remaining:
        results = []
        for effect in remaining:
            finding = _estimate(sub, params, effect, [e for e, _ in accepted])
            if finding is not None:
                results.append((effect, judge(sub, params, finding)))
        supported = [r for r in results if r[1].supported]
        last_round = [f for _, f in results]
        if not supported:
            pair = _supported_pair(sub, params, results, accepted)
            if pair is None:
                break
            params, accepted = pair
            remaining = [e for e in remaining if e not in [a for a, _ in accepted]]
            last_round = []
            continue
        effect, best = max(supported, key=lambda r: r[1].gain["heldout"]["relative_gain"])
        remaining.remove(effect)
        accepted.append((effect, best))
        params = best.after
        if len(accepted) > 1:
            params = _backfit(sub, params, accepted)
    rejected = [f for f in last_round if not f.supported]
    return params, [f for _, f in accepted] + rejected


def _supported_pair(sub, params, results, accepted):
    """Two candidates that only together give a supported gain (interacting effects): (model, accepted) or None."""
    helpful = [(e, f) for e, f in results if f.large_enough and f.gain["heldout"]["relative_gain"] > 0]
    best = None
    for i, (e1, _) in enumerate(helpful):
        for e2, _ in helpful[i + 1:]:
            trial_accepted = [(e, copy.copy(f)) for e, f in accepted]
            f1 = _estimate(sub, params, e1, [e for e, _ in accepted])
            f2 = _estimate(sub, f1.after, e2, [e for e, _ in accepted] + [e1])
            both = trial_accepted + [(e1, f1), (e2, f2)]
            f2.after = _backfit(sub, f2.after, both)
            judge(sub, params, f2)
            if f2.supported and f1.large_enough and f2.large_enough and (
                    best is None or f2.gain["heldout"]["relative_gain"] > best[0]):
                best = (f2.gain["heldout"]["relative_gain"], f2.after, both, f1, f2)
    if best is None:
        return None
    _, model, both, f1, f2 = best
    f1.gain, f1.confidence, f1.supported = f2.gain, f2.confidence, True
    f1.evidence = dict(f1.evidence, accepted_with=f2.name)
    f2.evidence = dict(f2.evidence, accepted_with=f1.name)
    return model, both


def _estimate(sub, params, effect, accepted):
    """Estimate ``effect`` on top of ``params``, re-estimating the accepted effects once with it in place."""
    finding = effect(sub, params)
    if finding is None or not accepted:
        return finding
    trial = finding.after
    for other in accepted:
        trial = other(sub, trial).after
    again = effect(sub, trial)
    finding.parameters, finding.after, finding.evidence = again.parameters, again.after, again.evidence
    finding.large_enough = again.large_enough
    return finding


def _backfit(sub, params, accepted, passes=2):
    """Re-estimate each accepted effect with the others in place (coordinate descent); return the new model."""
    for _ in range(passes):
        for effect, finding in accepted:
            again = effect(sub, params)
            finding.parameters, finding.after, finding.evidence = again.parameters, again.after, again.evidence
            params = again.after
    return params
