"""Stepwise effect selection, as SequentialFeatureSelector; thresholds here and in analysis.effects.
"""

from functools import partial

import numpy as np

from ecuboost.analysis.effects import (MIN_CONFIDENCE, MIN_GAIN, block_means, bootstrap_confidence,
                                       training_sse)
from ecuboost.units import QUANTITY_UNITS

BACKFIT_PASSES = 2
"""Backfitting passes at least."""
BACKFIT_TOLERANCE = 1e-3
"""Training-error share a further pass must take off."""
BACKFIT_MAX_PASSES = 8
"""Backfitting passes at most."""
PAIR_TRAINING_GAIN = 0.01
"""Training-error share a candidate must take off alone to enter a rival pair."""


class Selector:
    """Stepwise selection on ``sub`` or one fold."""

    def __init__(self, sub):
        self.sub = sub

    def select(self, model, effects):
        """Forward then backward selection: (model, findings)."""
        sub = self.sub
        remaining = list(effects)
        accepted, last_round, start = [], [], model
        while remaining:
            results = []
            others = [e for e, _ in accepted]
            baseline = partial(refit_accepted, model, others) if others else None
            for effect in remaining:
                finding = self.estimate_with(model, effect, others)
                if finding is not None:
                    results.append((effect, judge(sub, model, finding, partial(refit_one, model, effect, others),
                                                  baseline)))
            supported = [r for r in results if r[1].supported]
            last_round = [f for _, f in results]
            single = max(supported, key=lambda r: r[1].gain["heldout"]["relative_gain"]) if supported else None
            if single is None:
                pair = self.supported_pair(model, results, accepted, baseline)
            elif sub.scheme.refit:  # a short record: two weak effects may explain what one stands in for
                pair = self.rival_pair(model, results, accepted, baseline, single)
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
                model, accepted = self.backfit(model, accepted)
        rejected = [f for f in last_round if not f.supported]
        dropped = []
        if sub.scheme.refit:  # a short, cross-validated record, where effects trade with each other most
            model, accepted, dropped = self.backward(start, model, accepted)
        return model, [f for _, f in accepted] + dropped + rejected

    def backward(self, start, model, accepted):
        """Drop effects unsupported once the rest are refitted."""
        sub, dropped = self.sub, []
        while len(accepted) > 1:
            for i, (effect, finding) in enumerate(accepted):
                if "accepted_with" in finding.evidence:
                    continue
                without, others = self.estimated_from(start, accepted[:i] + accepted[i + 1:])
                kinds = [e for e, _ in others]
                again = self.estimate_with(without, effect, kinds)
                refit, baseline = partial(refit_one, without, effect, kinds), partial(refit_accepted, without, kinds)
                judged = None if again is None else judge(sub, without, again, refit, baseline)
                if judged is None or not judged.supported:
                    last = judged or finding
                    why = "not supported once the other accepted effects are estimated without it"
                    dropped.append(last.replace(supported=False, evidence=dict(last.evidence, dropped=why)))
                    model, accepted = without, others
                    break
            else:
                break
        return model, accepted, dropped

    def estimated_from(self, start, accepted):
        """``accepted`` re-estimated from ``start``, backfitted."""
        model, out = start, []
        for effect, finding in accepted:
            again = effect.estimate(self.sub, model)
            if again is not None:
                model = again.after
                finding = finding.replace(parameters=again.parameters, after=again.after, evidence=again.evidence)
            out.append((effect, finding))
        return self.backfit(model, out) if len(out) > 1 else (model, out)

    def supported_pair(self, model, results, accepted, baseline):
        """Best pair supported only together."""
        helpful = [(e, f) for e, f in results if f.large_enough and f.gain["heldout"]["relative_gain"] > 0]
        best = None
        for i, (e1, _) in enumerate(helpful):
            for e2, _ in helpful[i + 1:]:
                _, _, after, both = self.estimate_pair(model, e1, e2, accepted)
                f2 = judge(self.sub, model, both[-1][1].replace(after=after),
                           partial(refit_pair, model, e1, e2, accepted), baseline)
                f1 = both[-2][1]
                if f2.supported and f1.large_enough and f2.large_enough and (
                        best is None or f2.gain["heldout"]["relative_gain"] > best[0]):
                    best = (f2.gain["heldout"]["relative_gain"], after, both[:-2], (e1, f1), (e2, f2))
        if best is None:
            return None
        _, after, before, (e1, f1), (e2, f2) = best
        return accepted_pair(after, before, e1, f1, e2, f2)

    def rival_pair(self, model, results, accepted, baseline, single):
        """Other pair supported over ``single``, or None."""
        sub, (effect, finding) = self.sub, single
        lowering = [(e, f) for e, f in results if e is not effect
                    and f.gain["after"] < (1.0 - PAIR_TRAINING_GAIN) * f.gain["before"]]
        best = None
        for i, (e1, _) in enumerate(lowering):
            for e2, _ in lowering[i + 1:]:
                f1, f2, after, both = self.estimate_pair(model, e1, e2, accepted)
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
        over = {"effect": effect.name, "relative_gain": over_single.gain["heldout"]["relative_gain"],
                "confidence": over_single.confidence}
        return accepted_pair(after, both[:-2], e1, f1, e2, f2.replace(evidence=dict(f2.evidence, over_single=over)))

    def estimate_pair(self, model, e1, e2, accepted):
        """e1 then e2, backfitted: (f1, f2, model, all)."""
        f1 = self.estimate_with(model, e1, [e for e, _ in accepted])
        f2 = None if f1 is None else self.estimate_with(f1.after, e2, [e for e, _ in accepted] + [e1])
        if f2 is None:
            return f1, f2, model, []
        after, both = self.backfit(f2.after, accepted + [(e1, f1), (e2, f2)])
        return f1, f2, after, both

    def estimate_with(self, model, effect, accepted):
        """``effect``, re-estimated after refitting ``accepted``."""
        sub = self.sub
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

    def backfit(self, model, accepted):
        """Coordinate descent over accepted effects."""
        sub, accepted = self.sub, list(accepted)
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


def accepted_pair(after, before, e1, f1, e2, f2):
    """(model, accepted) plus the pair, judged as one, each naming its partner."""
    f1 = f1.replace(gain=f2.gain, confidence=f2.confidence, supported=True,
                    evidence=dict(f1.evidence, accepted_with=f2.name))
    f2 = f2.replace(evidence=dict(f2.evidence, accepted_with=f1.name))
    return after, before + [(e1, f1), (e2, f2)]


def refit_accepted(model, accepted, view):
    """Refit all on fold ``view``."""
    model = view.fit_free(model)
    for effect in accepted:
        again = effect.estimate(view, model)
        model = model if again is None else again.after
    return model


def refit_one(model, effect, accepted, view):
    """``model`` plus ``effect`` on ``view`` (as is where it cannot be)."""
    finding = Selector(view).estimate_with(model, effect, accepted)
    return model if finding is None else finding.after


def refit_pair(model, e1, e2, accepted, view):
    """``model`` plus e1, e2 on ``view``."""
    return Selector(view).estimate_pair(model, e1, e2, accepted)[2]


def judge(sub, before, finding, refit, baseline=None):
    """``finding`` with gain (MSE, units^2), confidence, support."""
    r0, v0 = heldout_errors(sub, before, baseline or before_refitted(before))
    r1_train = sub.residual(finding.after)
    r1, v1 = heldout_errors(sub, finding.after, refit)
    mse0, mse1, rel, confidence = heldout_gain(sub, r0 * r0, r1 * r1)
    gain = {
        "metric": f"mean squared error of {sub.signal} ({QUANTITY_UNITS[sub.signal]}^2)",
        "before": float(np.mean(sub.residual(before)[sub.train] ** 2)),
        "after": float(np.mean(r1_train[sub.train] ** 2)),
        "heldout": {"before": mse0, "after": mse1, "relative_gain": rel, "scheme": sub.scheme.describe(),
                    "samples": int(sub.heldout.sum())},
    }
    supported = rel >= MIN_GAIN and confidence >= MIN_CONFIDENCE
    if v0[sub.heldout].any() or v1[sub.heldout].any():
        # input noise favours a smoother prediction: the gain must also hold net of each model's expected share of it
        net0, net1, net_rel, net_confidence = heldout_gain(sub, r0 * r0 - v0, r1 * r1 - v1)
        gain["heldout"]["net_of_input_noise"] = {
            "before": net0, "after": net1, "relative_gain": net_rel, "confidence": net_confidence,
            "input_noise_before": float(np.mean(v0[sub.heldout])), "input_noise_after": float(np.mean(v1[sub.heldout]))}
        supported = supported and net_rel >= MIN_GAIN
    return finding.replace(gain=gain, confidence=confidence, supported=bool(finding.large_enough and supported))


def heldout_residual(sub, model, refit):
    """Held-out residual."""
    return heldout_errors(sub, model, refit)[0]


def heldout_errors(sub, model, refit):
    """(held-out residual, its input-noise share)."""
    def share(view, fitted):
        """Input noise share (0 if none)."""
        noise = view.input_noise(fitted)
        return np.zeros(len(sub.data)) if noise is None else noise

    if not sub.scheme.refit:
        return sub.residual(model), share(sub, model)
    r, v = np.zeros(len(sub.data)), np.zeros(len(sub.data))
    for view in sub.folds():
        fitted = refit(view)
        r[view.heldout] = view.residual(fitted)[view.heldout]
        v[view.heldout] = share(view, fitted)[view.heldout]
    return r, v


def heldout_gain(sub, e0, e1):
    """(mean e0, mean e1, gain, bootstrap P(e0 > e1))."""
    mse0 = float(np.mean(e0[sub.heldout]))
    mse1 = float(np.mean(e1[sub.heldout]))
    confidence = bootstrap_confidence(block_means(e0 - e1, sub.data["t"], sub.heldout, weighted=True))
    return mse0, mse1, (1.0 - mse1 / mse0 if mse0 > 0 else 0.0), confidence


def before_refitted(before):
    """``before`` refitted on ``view``."""
    return lambda view: view.fit_free(before)
