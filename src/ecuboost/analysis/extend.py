"""Greedy model extension: per submodel, apply the best supported effect, refit, repeat until none is left.

Submodels run in data-flow order (pressure, position, boost) and share one model, so an effect
found on p_wg (e.g. its pulsation) also cleans the position submodel's input, and the boost submodel
simulates the plant with the actuator as extended. The feeding pressures p_ac, p_bc are judged last,
against the plant; a sensor error found there is taken off the logged pressure and the analysis runs
again (FEED_PASSES), so the actuator paths they feed are not blamed for it.
"""

from dataclasses import dataclass, field
from functools import partial
from types import MappingProxyType

import numpy as np

from ecuboost.analysis import engine, submodels, validation
from ecuboost.analysis.boost import BoostModel
from ecuboost.analysis.effects.sensor import SensorBias
from ecuboost.analysis.fallback import fallback_of
from ecuboost.analysis.effects import candidates, judge, load_catalogue, training_sse
from ecuboost.analysis.model import nominal_model
from ecuboost.analysis.residuals import whiteness

MIN_EXPLAINED = 0.5
"""A submodel whose extended model explains less of its output's variance than this has the wrong structure:
reported as model_structure, its catalogue findings withheld (the feedforward check, which predicts a
correction rather than its output, is exempt); an empirical fallback of the path (analysis.fallback) takes
its place and the effects it can carry are tested on it (withheld too if it explains less than this). A model
whose residual is white describes its output whatever the share: an output that barely moves beyond its sensor
noise (a steady record) leaves nothing for a structure to explain."""
FEED_PASSES = 3
"""Passes at most: each takes off the feeding pressures the sensor errors the pass before found on them."""
FEED_SETTLED_KPA = 0.1
FEED_SETTLED_S = 0.01
"""Feeding-pressure offsets (kPa) and lags (s) that change less than these from one pass to the next are settled."""
BACKFIT_PASSES = 2
"""Passes of the coordinate descent over the accepted effects always made ..."""
BACKFIT_TOLERANCE = 1e-3
"""... and more while one lowers the training error by this share (coupled parameters, e.g. a gain and the lead of the
dynamics, converge slowly) ..."""
BACKFIT_MAX_PASSES = 8
"""... up to this many."""
BOOST_PRESSURES = ("p_ic", "p_im", "p_ac")
"""Pressures the plant's boost level sets, each read by its own sensor."""
SAME_OFFSET_KPA = 0.3
"""Offsets (kPa) of two boost pressures this close are one offset."""


@dataclass(frozen=True)
class Analysis:
    """Outcome: validation scheme, submodels, nominal (free parameters fitted) and extended models, findings,
    missing columns per unchecked submodel, estimated columns."""

    scheme: object
    submodels: dict
    fitted: object
    extended: object
    findings: list
    missing: dict
    estimated: dict
    structure: list
    """Submodels whose structure cannot reproduce the data (``model_structure``), with the evidence and fallback."""
    fallbacks: dict = field(default_factory=dict)
    """Submodel name -> the empirical fallback that replaced it (model_structure)."""
    feeds: dict = field(default_factory=dict)
    """Feeding pressure -> its sensor terms found on its own path (offset kPa, gain, lag s, pulsation), taken off the
    logged pressure before it fed the actuator map."""


def analyse(data, plant_params=None, calibration=None, for_report=False) -> Analysis:
    """Fit, test every catalogue effect, extend the model; return it.

    ``plant_params``: the plant the model starts from (default the shipped file); ``calibration``: the
    one the logged ECU ran (its feedforward axes and Kp), if known; ``for_report``: a report follows, so the
    plant with the fitted nominal actuator (what the report's residuals before the extension need) is simulated
    in a second thread while the model is extended.
    """
    load_catalogue()
    scheme = validation.choose(data)
    feeds = {}
    for _ in range(FEED_PASSES):
        analysis = analyse_pass(data, scheme, plant_params, calibration, feeds, for_report)
        found = feed_sensors(analysis)
        if settled(found, feeds):
            break
        feeds = found
    return analysis


def settled(found, taken_off):
    """Whether the feed sensors ``found`` in a pass are those ``taken_off`` before it (same signals, offsets within
    FEED_SETTLED_KPA, lags within FEED_SETTLED_S)."""
    return found.keys() == taken_off.keys() and all(
        abs(found[s].bias - taken_off[s].bias) < FEED_SETTLED_KPA and abs(found[s].lag_s - taken_off[s].lag_s)
        < FEED_SETTLED_S for s in found)


def feed_sensors(analysis):
    """Sensor terms of the extended model on every feeding pressure with a supported finding."""
    signals = {f.signal for f in analysis.findings if f.supported and f.signal in submodels.FEEDS}
    return {s: analysis.extended.sensor(s) for s in sorted(signals)}


def analyse_pass(data, scheme, plant_params, calibration, feeds, for_report=False) -> Analysis:
    """One pass of ``analyse`` with the sensor terms ``feeds`` {signal: Sensor} taken off the feeding pressures
    (``for_report``: see analyse)."""
    subs, missing, estimated = submodels.build(data, scheme, plant_params, calibration)
    model = nominal_model(plant_params).replace(feeds=MappingProxyType(feeds))
    for sub in subs.values():
        model = sub.fit_free(model)
    fitted = model
    plant_paths = [sub for sub in subs.values() if isinstance(sub, BoostModel)]
    if for_report and plant_paths:
        plant_paths[0].prefetch(fitted)  # the plant paths share their simulations
    findings, structure, fallbacks = [], [], {}
    for name, sub in subs.items():
        sub.nominal = fitted
        start = sub.fit_free(model)
        model, found = extend_submodel(sub, start, candidates(sub))
        share = explained_share(sub, model)
        described = sub.signal == "u_fb" or describes(sub, model)
        other_engine, found = engine.check(sub, start, found, described, data.source, plant_params is not None)
        if other_engine is not None:
            structure.append(other_engine)  # fit the engine first: nothing is named against another one
            model = start
        if not described:
            # the catalogue cannot name what this structure does not describe: withhold its names, go on on a fallback
            found = withheld(found, "model_structure")
            fallback = fallback_of(sub, start)
            fallback.nominal = start
            tried = candidates(fallback)
            model, on_fallback = extend_submodel(fallback, start, tried)
            fallback_share = explained_share(fallback, model)
            on_fallback = [f.replace(evidence=dict(f.evidence, path="empirical fallback")) for f in on_fallback]
            fallback_describes = describes(fallback, model)
            if not fallback_describes:
                on_fallback, model = withheld(on_fallback, "model_structure of the fallback"), start
            structure.append({"submodel": name, "signal": sub.signal, "inputs": list(sub.inputs),
                              "explained_share_nominal": explained_share(sub, start),
                              "explained_share_extended": share, "threshold": MIN_EXPLAINED,
                              "fallback": dict(fallback.describe(model), explained_share=fallback_share,
                                               describes=fallback_describes,
                                               tested=[e.name for e in tried],
                                               supported=[f.name for f in on_fallback if f.supported])})
            if fallback_describes:
                fallbacks[name] = fallback
            found += on_fallback
        findings.extend(found)
    findings = common_offsets(findings)
    return Analysis(scheme, subs, fitted, model, findings, missing, estimated, structure, fallbacks,
                    {s: {"bias_kPa": v.bias, "gain": v.gain, "lag_s": v.lag_s, "pulsation": v.pulsation is not None}
                     for s, v in feeds.items()})


def common_offsets(findings):
    """``findings`` with supported sensor offsets on two or more boost pressures (BOOST_PRESSURES) that agree within
    SAME_OFFSET_KPA withheld: separate sensors that read the same offset say the plant's boost level is off."""
    offsets = [f for f in findings if f.supported and f.name == SensorBias.name and f.signal in BOOST_PRESSURES]
    same = [f for f in offsets if any(g is not f and abs(g.parameters["bias"] - f.parameters["bias"]) <= SAME_OFFSET_KPA
                                      for g in offsets)]
    if not same:
        return findings
    reason = ("the same offset on " + ", ".join(f"{f.signal} ({f.parameters['bias']:+.2f} kPa)" for f in same)
              + ": the plant's boost level is off, not these sensors")
    return [withheld([f], reason)[0] if any(f is g for g in same) else f for f in findings]


def withheld(findings, reason):
    """``findings`` not supported, their evidence naming the ``reason``."""
    return [f.replace(supported=False, evidence=dict(f.evidence, withheld=reason)) for f in findings]


def explained_share(sub, model):
    """Share of the variance of the submodel's measured output (usable samples) that ``model`` explains."""
    y = sub.data[sub.signal][sub.usable]
    total = float(np.var(y)) if y.size else 0.0
    return 1.0 - float(np.var(sub.residual(model)[sub.usable])) / total if total > 0 else 1.0


def describes(sub, model):
    """Tell whether ``model`` describes the submodel's output: MIN_EXPLAINED of its variance, or a white residual."""
    if explained_share(sub, model) >= MIN_EXPLAINED:
        return True
    return whiteness(sub.residual(model)[sub.usable], sub.data.fs_hz)["white"]


def extend_submodel(sub, model, effects):
    """Greedy forward selection of supported effects (single, else pairs) on one submodel; return (model, findings)."""
    remaining = list(effects)
    accepted, last_round, start = [], [], model
    while remaining:
        results = []
        others = [e for e, _ in accepted]
        baseline = partial(refit_accepted, model, others) if others else None
        for effect in remaining:
            finding = estimate_with(sub, model, effect, others)
            if finding is not None:
                results.append((effect, judge(sub, model, finding, partial(refit_one, model, effect, others),
                                              baseline)))
        supported = [r for r in results if r[1].supported]
        last_round = [f for _, f in results]
        single = max(supported, key=lambda r: r[1].gain["heldout"]["relative_gain"]) if supported else None
        if single is None:
            pair = supported_pair(sub, model, results, accepted, baseline)
        elif sub.scheme.refit:  # a short, cross-validated record: two weak effects may explain what one stands in for
            pair = rival_pair(sub, model, results, accepted, baseline, single)
        else:
            pair = None
        if pair is not None:
            model, accepted = pair
            remaining = [e for e in remaining if e not in [a for a, _ in accepted]]
            last_round = []
            continue
        if single is None:
            break
        effect, best = single
        remaining.remove(effect)
        accepted.append((effect, best))
        model = best.after
        if len(accepted) > 1:
            model, accepted = backfit(sub, model, accepted)
    rejected = [f for f in last_round if not f.supported]
    dropped = []
    if sub.scheme.refit:  # a short, cross-validated record, where effects trade with each other most
        model, accepted, dropped = backward(sub, start, model, accepted)
    return model, [f for _, f in accepted] + dropped + rejected


def backward(sub, start, model, accepted):
    """Backward elimination: drop an accepted effect (not one of a pair) that the held-out data do not support once the
    others are estimated without it (it stood in for them); return (model, accepted, dropped findings)."""
    dropped = []
    while len(accepted) > 1:
        for i, (effect, finding) in enumerate(accepted):
            if "accepted_with" in finding.evidence:
                continue
            without, others = estimated_from(sub, start, accepted[:i] + accepted[i + 1:])
            kinds = [e for e, _ in others]
            again = estimate_with(sub, without, effect, kinds)
            judged = None if again is None else judge(sub, without, again, partial(refit_one, without, effect, kinds),
                                                      partial(refit_accepted, without, kinds))
            if judged is None or not judged.supported:
                last = judged or finding
                dropped.append(last.replace(supported=False, evidence=dict(
                    last.evidence, dropped="not supported once the other accepted effects are estimated without it")))
                model, accepted = without, others
                break
        else:
            break
    return model, accepted, dropped


def estimated_from(sub, start, accepted):
    """The ``accepted`` (effect, finding) pairs estimated one after another from ``start``, then backfitted: (model,
    accepted)."""
    model, out = start, []
    for effect, finding in accepted:
        again = effect.estimate(sub, model)
        if again is not None:
            model = again.after
            finding = finding.replace(parameters=again.parameters, after=again.after, evidence=again.evidence)
        out.append((effect, finding))
    return backfit(sub, model, out) if len(out) > 1 else (model, out)


def supported_pair(sub, model, results, accepted, baseline):
    """Two candidates that only together give a supported gain over ``baseline`` (``view -> model`` without them, as
    judge takes it) (interacting effects): (model, accepted) or None."""
    helpful = [(e, f) for e, f in results if f.large_enough and f.gain["heldout"]["relative_gain"] > 0]
    best = None
    for i, (e1, _) in enumerate(helpful):
        for e2, _ in helpful[i + 1:]:
            _, _, after, both = estimate_pair(sub, model, e1, e2, accepted)
            f2 = judge(sub, model, both[-1][1].replace(after=after), partial(refit_pair, model, e1, e2, accepted),
                       baseline)
            f1 = both[-2][1]
            if f2.supported and f1.large_enough and f2.large_enough and (
                    best is None or f2.gain["heldout"]["relative_gain"] > best[0]):
                best = (f2.gain["heldout"]["relative_gain"], after, both[:-2], (e1, f1), (e2, f2))
    if best is None:
        return None
    _, after, before, (e1, f1), (e2, f2) = best
    return accepted_pair(after, before, e1, f1, e2, f2)


def accepted_pair(after, before, e1, f1, e2, f2):
    """(model, accepted) with the pair e1, e2 accepted after the ``before`` (effect, finding) pairs; f2 carries the pair's
    judgement, which f1 shares, and each names its partner."""
    f1 = f1.replace(gain=f2.gain, confidence=f2.confidence, supported=True,
                    evidence=dict(f1.evidence, accepted_with=f2.name))
    f2 = f2.replace(evidence=dict(f2.evidence, accepted_with=f1.name))
    return after, before + [(e1, f1), (e2, f2)]


PAIR_TRAINING_GAIN = 0.01
"""Share of the training error a candidate must take off alone to enter a rival pair."""


def rival_pair(sub, model, results, accepted, baseline, single):
    """Two other candidates that together explain more than the best supported ``single`` (effect, finding) does (e.g. a
    map's plateau and a play, which an offset stands in for while either is estimated alone): the pair of candidates,
    each taking PAIR_TRAINING_GAIN of the training error off alone, whose joint estimate fits the training samples
    best, accepted as (model, accepted) when it fits them better than the single and the held-out data support it
    over the single (refitted on the same folds), else None."""
    effect, finding = single
    lowering = [(e, f) for e, f in results if e is not effect
                and f.gain["after"] < (1.0 - PAIR_TRAINING_GAIN) * f.gain["before"]]
    best = None
    for i, (e1, _) in enumerate(lowering):
        for e2, _ in lowering[i + 1:]:
            f1, f2, after, both = estimate_pair(sub, model, e1, e2, accepted)
            sse = training_sse(sub, sub.predict(after)) if f2 is not None else np.inf
            if best is None or sse < best[0]:
                best = (sse, e1, e2, after, both)
    if best is None or best[0] >= training_sse(sub, sub.predict(finding.after)):
        return None
    _, e1, e2, after, both = best
    f1, f2 = both[-2][1], both[-1][1]
    if not (f1.large_enough and f2.large_enough):
        return None
    others = [e for e, _ in accepted]
    over_single = judge(sub, finding.after, f2.replace(after=after), partial(refit_pair, model, e1, e2, accepted),
                        partial(refit_one, model, effect, others))
    if not over_single.supported:
        return None
    f2 = judge(sub, model, f2.replace(after=after), partial(refit_pair, model, e1, e2, accepted), baseline)
    return accepted_pair(after, both[:-2], e1, f1, e2, f2.replace(evidence=dict(
        f2.evidence, over_single={"effect": effect.name, "relative_gain": over_single.gain["heldout"]["relative_gain"],
                                  "confidence": over_single.confidence})))


def refit_accepted(model, accepted, view):
    """``model`` with its free parameters and the accepted effects re-estimated on the fold ``view``: the baseline a
    candidate is judged against under cross-validation, refitted as the candidate's own fold model is."""
    model = view.fit_free(model)
    for effect in accepted:
        again = effect.estimate(view, model)
        model = model if again is None else again.after
    return model


def refit_one(model, effect, accepted, view):
    """The model extended by ``effect`` (with the accepted effects re-estimated) on the fold ``view`` (``model`` itself
    when the fold's training samples cannot estimate it)."""
    finding = estimate_with(view, model, effect, accepted)
    return model if finding is None else finding.after


def refit_pair(model, e1, e2, accepted, view):
    """The model extended by the pair e1, e2 (with the accepted findings) on the fold ``view``."""
    return estimate_pair(view, model, e1, e2, accepted)[2]


def estimate_pair(sub, model, e1, e2, accepted):
    """Effects e1 then e2 estimated on top of ``model`` and backfitted with the accepted ones: f1, f2, model, all
    (``model`` and no findings when the samples cannot estimate one of them)."""
    f1 = estimate_with(sub, model, e1, [e for e, _ in accepted])
    f2 = None if f1 is None else estimate_with(sub, f1.after, e2, [e for e, _ in accepted] + [e1])
    if f2 is None:
        return f1, f2, model, []
    after, both = backfit(sub, f2.after, accepted + [(e1, f1), (e2, f2)])
    return f1, f2, after, both


def estimate_with(sub, model, effect, accepted):
    """Estimate ``effect`` on top of ``model``, re-estimating the accepted effects once with it in place."""
    finding = effect.estimate(sub, model)
    if finding is None or not accepted:
        return finding
    trial = finding.after
    for other in accepted:
        again = other.estimate(sub, trial)
        trial = trial if again is None else again.after
    again = effect.estimate(sub, trial)
    if again is None:
        return finding
    return finding.replace(parameters=again.parameters, after=again.after, evidence=again.evidence,
                           large_enough=again.large_enough)


def backfit(sub, model, accepted):
    """Re-estimate each accepted effect with the others in place (coordinate descent): BACKFIT_PASSES passes, then more
    while a pass lowers the training error by BACKFIT_TOLERANCE, at most BACKFIT_MAX_PASSES; return (model, accepted)."""
    accepted = list(accepted)
    sse = training_sse(sub, sub.predict(model))
    for done in range(1, BACKFIT_MAX_PASSES + 1):
        for i, (effect, finding) in enumerate(accepted):
            again = effect.estimate(sub, model)
            if again is None:  # these samples cannot estimate it: it keeps its estimate
                continue
            accepted[i] = (effect, finding.replace(parameters=again.parameters, after=again.after,
                                                   evidence=again.evidence))
            model = again.after
        before, sse = sse, training_sse(sub, sub.predict(model))
        if done >= BACKFIT_PASSES and sse > (1.0 - BACKFIT_TOLERANCE) * before:
            break
    return model, accepted
