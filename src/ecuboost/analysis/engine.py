"""Whether a path's data come from another engine: then level and scale effects are no causes; ``ecuboost fit`` is.

Another engine: a gain beyond MAX_GAIN_RATIO or offset beyond MAX_BIAS_KPA explains the path, or the model
explains under MIN_EXPLAINED (error MIN_RELATIVE_RMS) and no extension does.
"""

import numpy as np

from ecuboost.units import QUANTITY_UNITS

MIN_EXPLAINED = 0.5
"""Least share of a path's output variance (bias counted) the model explains on the same engine."""
MAX_GAIN_RATIO = 1.5
"""Largest boost gain ratio (or its inverse) a catalogue gain_error stands for on the same engine."""
MAX_BIAS_KPA = 10.0
"""Largest offset (kPa) of a boost pressure a catalogue sensor_bias stands for on the same engine."""
PLANT_SIGNALS = ("p_ic", "p_im", "m_air", "w_tc")
"""Plant outputs whose nominal error can say that the engine is another."""
PRESSURES = ("p_ic", "p_im")
MIN_RELATIVE_RMS = 0.2
"""Least RMS error, as a share of the output's mean rise above p_amb, of another engine (not a small sensor offset)."""


def nominal_share(sub, model):
    """1 - MSE / variance of the output under ``model`` (usable samples, bias counted)."""
    y = sub.data[sub.signal][sub.usable]
    if y.size == 0 or float(np.var(y)) <= 0.0:
        return 1.0
    r = sub.residual(model)[sub.usable]
    return 1.0 - float(np.mean(r * r)) / float(np.var(y))


def check(sub, start, found, described, source, model_given):
    """(report entry or None, ``found`` withheld on another engine); ``start``: the fitted model."""
    if sub.signal not in PLANT_SIGNALS:
        return None, found
    share = nominal_share(sub, start)
    supported = [f for f in found if f.supported]
    gain = next((f.gain_ratio for f in supported if f.gain_ratio is not None), None)
    far_gain = gain is not None and max(gain, 1.0 / gain) > MAX_GAIN_RATIO
    bias = next((f.offset for f in supported if f.offset is not None), None)
    far_bias = bias is not None and sub.signal in PRESSURES and abs(bias) > MAX_BIAS_KPA
    r = sub.residual(start)[sub.usable]
    y = sub.data[sub.signal][sub.usable]
    level = float(np.mean(np.abs(y - sub.data["p_amb"][sub.usable] if sub.signal in PRESSURES else y))) if y.size else 0.0
    large = bool(r.size) and float(np.sqrt(np.mean(r * r))) >= MIN_RELATIVE_RMS * level
    if not (far_gain or far_bias or (share < MIN_EXPLAINED and large and not described)):
        return None, found
    figures = {"bias": float(np.mean(r)), "rms": float(np.sqrt(np.mean(r * r))), "unit": QUANTITY_UNITS[sub.signal],
               "explained_share_nominal": share, "threshold": MIN_EXPLAINED,
               "gain_ratio": gain if far_gain else None, "max_gain_ratio": MAX_GAIN_RATIO,
               "offset": bias if far_bias else None, "max_offset_kPa": MAX_BIAS_KPA}
    model = "MODEL.toml"
    entry = {"submodel": sub.name, "signal": sub.signal, "kind": "different engine", **figures,
             "against": "the model given (--model)" if model_given else "the shipped plant",
             "commands": [f"ecuboost fit {source} -o {model}", f"ecuboost analyze {source} --model {model}"]}
    reason = "different engine: the model is another engine on this path, fit it (ecuboost fit) first"
    kept = [f.replace(supported=False, evidence=dict(f.evidence, withheld=reason)) if f.supported else f
            for f in found]
    return entry, kept


def line(m):
    """Report line: path, figures, commands to fit the engine."""
    gain = f", a boost gain of x{m['gain_ratio']:.2f} would be needed" if m["gain_ratio"] is not None else ""
    if m["offset"] is not None:
        gain += f", an offset of {m['offset']:+.3g} {m['unit']} would be needed"
    return (f"{m['submodel']} ({m['signal']}): different engine: against {m['against']} the bias is "
            f"{m['bias']:+.3g} {m['unit']}, RMS {m['rms']:.3g} {m['unit']}, the model explains "
            f"{m['explained_share_nominal']:.0%} of its variance (bias counted){gain}; beyond what a catalogue effect "
            f"can be: fit the engine, then analyse against the fit: " + "; then ".join(m["commands"]))
