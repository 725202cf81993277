"""Per-submodel extension in data-flow order, rerun with feed sensor errors off.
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
"""Explained-variance share below which a submodel (residual not white) is replaced by analysis.fallback."""
FEED_PASSES = 3
"""Passes at most, each taking off the feed sensor errors of the last."""
FEED_SETTLED_KPA = 0.1
"""Feed offset change (kPa) between passes under which it is settled."""
FEED_SETTLED_S = 0.01
"""Feed lag change (s) between passes under which it is settled."""
BOOST_PRESSURES = ("p_ic", "p_im", "p_ac")
"""Pressures the boost level sets, each with its own sensor."""
SAME_OFFSET_KPA = 0.3
"""Boost-pressure offsets (kPa) this close are one."""


@dataclass(frozen=True)
class Analysis:
    """``analyse``'s outcome."""

    scheme: object
    submodels: dict
    fitted: object
    extended: object
    findings: list
    missing: dict
    estimated: dict
    structure: list
    """Report MODEL_STRUCTURE entries: paths that cannot reproduce the data."""
    fallbacks: dict = field(default_factory=dict)
    """Submodel -> its empirical fallback."""
    feeds: dict = field(default_factory=dict)
    """Feed -> sensor terms taken off it (offset kPa, gain, lag s, pulsation)."""


def analyse(data, plant_params=None, calibration=None, for_report=False) -> Analysis:
    """Fit, test and extend the model of ``plant_params``; ``for_report`` also runs the report's nominal plant."""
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
    """Whether ``found`` match ``taken_off`` within FEED_SETTLED_*."""
    return found.keys() == taken_off.keys() and all(
        abs(found[s].bias - taken_off[s].bias) < FEED_SETTLED_KPA and abs(found[s].lag_s - taken_off[s].lag_s)
        < FEED_SETTLED_S for s in found)


def feed_sensors(analysis):
    """Sensor terms on feeds with a supported finding."""
    signals = {f.signal for f in analysis.findings if f.supported and f.signal in submodels.FEEDS}
    return {s: analysis.extended.sensor(s) for s in sorted(signals)}


def analyse_pass(data, scheme, plant_params, calibration, feeds, for_report=False) -> Analysis:
    """One pass with sensor terms ``feeds`` off the feeds."""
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
    """Withhold agreeing BOOST_PRESSURES offsets: the boost level is off."""
    offsets = [f for f in findings if f.supported and f.offset is not None and f.signal in BOOST_PRESSURES]
    same = [f for f in offsets if any(g is not f and abs(g.offset - f.offset) <= SAME_OFFSET_KPA for g in offsets)]
    if not same:
        return findings
    reason = ("the same offset on " + ", ".join(f"{f.signal} ({f.offset:+.2f} kPa)" for f in same)
              + ": the plant's boost level is off, not these sensors")
    return [withheld([f], reason)[0] if any(f is g for g in same) else f for f in findings]


def withheld(findings, reason):
    """``findings`` withheld for ``reason``."""
    return [f.replace(supported=False, evidence=dict(f.evidence, withheld=reason)) for f in findings]


def explained_share(sub, model):
    """Output variance share ``model`` explains."""
    y = sub.data[sub.signal][sub.usable]
    total = float(np.var(y)) if y.size else 0.0
    return 1.0 - float(np.var(sub.residual(model)[sub.usable])) / total if total > 0 else 1.0


def describes(sub, model):
    """Whether ``model`` explains MIN_EXPLAINED or leaves white noise."""
    if explained_share(sub, model) >= MIN_EXPLAINED:
        return True
    return whiteness(sub.residual(model)[sub.usable], sub.data.fs_hz)["white"]
