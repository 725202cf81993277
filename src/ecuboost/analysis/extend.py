"""Model extension per submodel in data-flow order: select effects, check the structure, and run again with the
sensor errors found on the feeding pressures taken off (FEED_PASSES).
"""

from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from ecuboost.analysis import engine, submodels, validation
from ecuboost.analysis.boost import BoostModel
from ecuboost.analysis.effects import MODEL_STRUCTURE, candidates, load_catalogue
from ecuboost.analysis.fallback import fallback_of
from ecuboost.analysis.model import nominal_model
from ecuboost.analysis.residuals import whiteness
from ecuboost.analysis.selection import Selector

MIN_EXPLAINED = 0.5
"""Share of its output's variance below which a submodel's structure is wrong (unless its residual is white): its
findings are withheld and an empirical fallback (analysis.fallback) takes its place."""
FEED_PASSES = 3
"""Passes at most, each taking off the feeding pressures the sensor errors found the pass before."""
FEED_SETTLED_KPA = 0.1
"""Change of a feeding-pressure offset (kPa) from one pass to the next under which it is settled."""
FEED_SETTLED_S = 0.01
"""Change of a feeding-pressure lag (s) from one pass to the next under which it is settled."""
BOOST_PRESSURES = ("p_ic", "p_im", "p_ac")
"""Pressures the plant's boost level sets, each read by its own sensor."""
SAME_OFFSET_KPA = 0.3
"""Offsets (kPa) of two boost pressures this close are one offset."""


@dataclass(frozen=True)
class Analysis:
    """Outcome of ``analyse``: scheme, submodels, nominal and extended models, findings, columns."""

    scheme: object
    submodels: dict
    fitted: object
    extended: object
    findings: list
    missing: dict
    estimated: dict
    structure: list
    """The report's MODEL_STRUCTURE entries: paths whose structure cannot reproduce the data."""
    fallbacks: dict = field(default_factory=dict)
    """Submodel name -> the empirical fallback that replaced it."""
    feeds: dict = field(default_factory=dict)
    """Feeding pressure -> the sensor terms taken off it (offset kPa, gain, lag s, pulsation)."""


def analyse(data, plant_params=None, calibration=None, for_report=False) -> Analysis:
    """Fit, test every catalogue effect, extend the model from ``plant_params`` (default: the shipped plant).

    ``calibration``: the one the logged ECU ran; ``for_report``: the report's nominal plant runs meanwhile.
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
    """Whether the feed sensors ``found`` are those ``taken_off`` within FEED_SETTLED_KPA and FEED_SETTLED_S."""
    return found.keys() == taken_off.keys() and all(
        abs(found[s].bias - taken_off[s].bias) < FEED_SETTLED_KPA and abs(found[s].lag_s - taken_off[s].lag_s)
        < FEED_SETTLED_S for s in found)


def feed_sensors(analysis):
    """Sensor terms of the extended model on every feeding pressure with a supported finding."""
    signals = {f.signal for f in analysis.findings if f.supported and f.signal in submodels.FEEDS}
    return {s: analysis.extended.sensor(s) for s in sorted(signals)}


def analyse_pass(data, scheme, plant_params, calibration, feeds, for_report=False) -> Analysis:
    """One pass of ``analyse`` with the sensor terms ``feeds`` {signal: Sensor} off the feeding pressures."""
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
        model, found = Selector(sub).select(start, candidates(sub))
        share = explained_share(sub, model)
        described = sub.signal == "u_fb" or describes(sub, model)
        other_engine, found = engine.check(sub, start, found, described, data.source, plant_params is not None)
        if other_engine is not None:
            structure.append(other_engine)  # fit the engine first: nothing is named against another one
            model = start
        if not described:
            # the catalogue cannot name what this structure does not describe: withhold its names, go on on a fallback
            found = withheld(found, MODEL_STRUCTURE)
            fallback = fallback_of(sub, start)
            fallback.nominal = start
            tried = candidates(fallback)
            model, on_fallback = Selector(fallback).select(start, tried)
            fallback_share = explained_share(fallback, model)
            on_fallback = [f.replace(evidence=dict(f.evidence, path="empirical fallback")) for f in on_fallback]
            fallback_describes = describes(fallback, model)
            if not fallback_describes:
                on_fallback, model = withheld(on_fallback, f"{MODEL_STRUCTURE} of the fallback"), start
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
    """``findings`` with agreeing offsets on several BOOST_PRESSURES withheld: the plant's boost level is off."""
    offsets = [f for f in findings if f.supported and f.offset is not None and f.signal in BOOST_PRESSURES]
    same = [f for f in offsets if any(g is not f and abs(g.offset - f.offset) <= SAME_OFFSET_KPA for g in offsets)]
    if not same:
        return findings
    reason = ("the same offset on " + ", ".join(f"{f.signal} ({f.offset:+.2f} kPa)" for f in same)
              + ": the plant's boost level is off, not these sensors")
    return [withheld([f], reason)[0] if any(f is g for g in same) else f for f in findings]


def withheld(findings, reason):
    """``findings`` not supported, their evidence naming the ``reason``."""
    return [f.replace(supported=False, evidence=dict(f.evidence, withheld=reason)) for f in findings]


def explained_share(sub, model):
    """Share of the variance of the measured output (usable samples) that ``model`` explains."""
    y = sub.data[sub.signal][sub.usable]
    total = float(np.var(y)) if y.size else 0.0
    return 1.0 - float(np.var(sub.residual(model)[sub.usable])) / total if total > 0 else 1.0


def describes(sub, model):
    """Whether ``model`` explains MIN_EXPLAINED of the output's variance or leaves a white residual."""
    if explained_share(sub, model) >= MIN_EXPLAINED:
        return True
    return whiteness(sub.residual(model)[sub.usable], sub.data.fs_hz)["white"]
