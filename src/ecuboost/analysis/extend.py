"""Greedy model extension: per submodel, apply the best supported effect, refit, repeat until none is left.

Submodels run in data-flow order (pressure, position, boost) and share one model dict, so an effect
found on p_wg (e.g. its pulsation) also cleans the position submodel's input, and the boost submodel
simulates the plant with the actuator as extended.
"""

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
    """Greedy forward selection of supported effects on one submodel; return (model, all findings)."""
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
            break
        effect, best = max(supported, key=lambda r: r[1].gain["heldout"]["relative_gain"])
        remaining.remove(effect)
        accepted.append((effect, best))
        params = best.after
        if len(accepted) > 1:
            params = _backfit(sub, params, accepted)
    rejected = [f for f in last_round if not f.supported]
    return params, [f for _, f in accepted] + rejected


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
