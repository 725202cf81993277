"""Analysis report: JSON, a markdown page with PNG plots, the extended model TOML."""

import numpy as np

from ecuboost.analysis import engine, residuals
from ecuboost.analysis.effects import EFFECTS, MODEL_STRUCTURE
from ecuboost.analysis.feedforward import FeedforwardModel
from ecuboost.analysis.model import plant_overrides
from ecuboost.atomicfile import output_dir, save_figure, write_text
from ecuboost.errors import DataFormatError
from ecuboost.jsonfile import plain
from ecuboost.tomlfile import write_toml
from ecuboost.units import QUANTITY_UNITS

PLOT_BINS = 4000
"""Bins of a plotted series' min/max envelope beyond twice this many samples (an hour at 80 Hz is 288,000)."""

def unexplained(analysis, stats):
    """Per non-white residual after the extension: dominant frequency (Hz) and top correlate."""
    out = []
    for name, sub in analysis.submodels.items():
        after = stats[name]["after"]
        if after["whiteness"]["white"]:
            continue
        xc = after["cross_correlation"]
        top = max(xc, key=lambda n: abs(xc[n]["corr"])) if xc else None
        out.append({"signal": sub.signal, "submodel": name, "rms": after["rms"],
                    "ljung_box_p": after["whiteness"]["p_value"],
                    "predictable_share": after["whiteness"]["predictable_share"], "dominant_hz": after["dominant_hz"],
                    "most_correlated": top, "correlation": xc[top]["corr"] if top else None})
    return out


def nominal_errors(analysis, stats):
    """Per checked path, the fitted nominal model's bias, RMS and worst speed region."""
    out = []
    for name, sub in analysis.submodels.items():
        before, after = stats[name]["before"], stats[name]["after"]
        regions = before.get("speed_regions", {})
        worst = max(regions, key=lambda k: regions[k]["rms"]) if regions else None
        names, *_ = sub.free_parameters(analysis.fitted)
        out.append({"path": name, "signal": sub.signal, "unit": QUANTITY_UNITS[sub.signal], "samples": before["samples"],
                    "bias": before["mean"], "rms": before["rms"], "rms_extended": after["rms"],
                    "worst_speed_region": dict(regions[worst], region=worst) if worst else None,
                    "free_parameters": {n: getattr(analysis.fitted, n) for n in names}})
    return out


def coverage(analysis):
    """Per submodel: checked with its (estimated, sensor-corrected) inputs, or the missing columns."""
    out = {name: {"checked": True, "signal": sub.signal, "inputs": list(sub.inputs),
                  "estimated": {c: how for c, how in analysis.estimated.items() if c in sub.inputs},
                  "corrected": {c: terms for c, terms in analysis.feeds.items() if c in sub.inputs}}
           for name, sub in analysis.submodels.items()}
    for name, absent in analysis.missing.items():
        out[name] = {"checked": False, "missing_columns": absent}
    return out


def build_report(analysis, data):
    """The JSON-ready report dict."""
    effects = []
    for f in sorted(analysis.findings, key=lambda f: (not f.supported, -f.gain["heldout"]["relative_gain"])):
        effects.append({"name": f.name, "signal": f.signal, "supported": f.supported,
                        "confidence": f.confidence, "parameters": EFFECTS[f.name].reported(f), "evidence": f.evidence,
                        "gain": f.gain})
    stats = {name: {"before": residuals.summary(sub, analysis.fitted),
                    "after": residuals.summary(analysis.fallbacks.get(name, sub), analysis.extended)}
             for name, sub in analysis.submodels.items()}
    records = [{"source": p.source, "samples": p.stop - p.start, "role": "held out" if p.heldout else "training"}
               for p in data.records()]
    return plain({"source": data.source, "samples": len(data), "sample_rate_hz": round(data.fs_hz, 6),
                  "records": records, "validation": analysis.scheme.describe(), "warnings": data.warnings,
                  "frames": data.frames, "coverage": coverage(analysis), "nominal_errors": nominal_errors(analysis, stats),
                  "effects": effects, MODEL_STRUCTURE: analysis.structure, "unexplained": unexplained(analysis, stats),
                  "residuals": stats})


def per_node(effect):
    """Whether a report entry names its parameters per node of the feedforward grid (its bins)."""
    return "bins" in effect["parameters"]


def feedforward_table(report):
    """Feedforward bin rows: (N, p_ref, correction, ci, seconds, note)."""
    for e in report["effects"]:
        if per_node(e):
            return [(b["N_rpm"], b["p_ref_kPa"], b["correction_pct"], b["ci95_pct"], b["samples_s"], b["note"])
                    for b in e["parameters"]["bins"]]
    return []


def feedforward_path_lines(report):
    """Per feedforward check, how the needed duty was found: the steady samples' gain, the loop's nodes."""
    out = []
    for e in report["effects"]:
        if not per_node(e):
            continue
        ev = e["evidence"]
        line = (f"feedforward: {ev['path']} (p_ref - p_ic RMS {ev['error_kPa_rms']:.2g} kPa on {ev['steady_samples']} "
                f"steady samples): the needed duty is the logged one plus the error through the local gain of "
                f"{ev['gain_source']} (+-{ev['gain_ci95_share']:.0%})")
        if ev["closed_loop_nodes"]:
            line += (f"; at {', '.join(ev['closed_loop_nodes'])} (under {FeedforwardModel.OWN_NODE_S:g} s of steady "
                     f"samples) the share the calibration's controller needs on the model")
        out.append(line)
    return out


def corrected_calibration(analysis, data):
    """The ECU's calibration plus the supported feedforward corrections."""
    sub = analysis.submodels.get("feedforward")
    if sub is None:
        raise DataFormatError(f"{data.source}: no feedforward check (missing columns "
                              f"{analysis.missing.get('feedforward')}), nothing to correct")
    cal = sub.calibration
    duty = np.asarray(cal.ff_duty, dtype=float)
    if analysis.extended.ff_correction is not None:
        duty = np.clip(duty + analysis.extended.ff_correction, cal.u_lo, cal.u_hi)
    return cal.updated({"feedforward": {"duty": np.round(duty, 2).tolist()}},
                       f"{cal.source} with the feedforward corrected from {data.source}")


def coverage_lines(report):
    """Per path: checked (inputs, estimated inputs) or not (missing columns)."""
    out = []
    for name, info in report["coverage"].items():
        if not info["checked"]:
            out.append(f"- {name}: not checked, missing {', '.join(info['missing_columns'])}")
            continue
        estimated = "".join(f"; {c} estimated as {how}" for c, how in info["estimated"].items())
        corrected = "".join(f"; {c} corrected for its sensor (offset {t['bias_kPa']:.2f} kPa, lag {t['lag_s']:.3f} s"
                            f"{', pulsation' if t['pulsation'] else ''})" for c, t in info["corrected"].items())
        out.append(f"- {name}: {info['signal']} from {', '.join(info['inputs'])}{estimated}{corrected}")
    return out


def structure_line(m, effects):
    """A path its structure cannot describe (fallback, its effects) or whose engine is another."""
    if m.get("kind") == "different engine":
        return engine.line(m)
    f = m["fallback"]
    unit = QUANTITY_UNITS[m["signal"]]
    line = (f"{m['submodel']} explains {m['explained_share_extended']:.0%} of {m['signal']} (nominal "
            f"{m['explained_share_nominal']:.0%}): its structure does not describe these data; empirical fallback: "
            f"map of {f['driver']} ({len(f['knots'])} knots, {f['map'][0]:.4g} to {f['map'][-1]:.4g} {unit}) with a "
            f"{f['tau_s']:.3g} s lag explains {f['explained_share']:.0%}")
    if not f["describes"]:
        line += ", under half: its findings are withheld too"
    line += f"; tested on it: {', '.join(f['tested']) or 'nothing'}"
    supported = [e for e in effects if e["supported"] and e["signal"] == m["signal"]
                 and e["evidence"].get("path") == "empirical fallback"]
    shown = "; ".join(f"{e['name']} " + ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
                                                  for k, v in e["parameters"].items()) for e in supported)
    return line + f"; supported: {shown or 'none'}"


def nominal_line(n):
    """The nominal model's error on one path (bias, RMS, worst band) in the signal's unit."""
    if n["rms"] is None:
        return f"{n['path']} ({n['signal']}): no sample to judge it on"
    unit, worst = n["unit"], n["worst_speed_region"]
    band = f", worst {worst['region']} (RMS {worst['rms']:.3g} {unit})" if worst else ""
    return (f"{n['path']} ({n['signal']}): bias {n['bias']:+.3g} {unit}, RMS {n['rms']:.3g} {unit} over "
            f"{n['samples']} samples{band}; {n['rms_extended']:.3g} {unit} after the named causes")


def net_gain(heldout):
    """Held-out gain net of the inputs' noise, as text ('' without)."""
    net = heldout.get("net_of_input_noise")
    return "" if net is None else f" (net {net['relative_gain']:.1%})"


def nominal_row(n):
    """Markdown row of nominal_errors entry ``n``."""
    unit, worst = n["unit"], n["worst_speed_region"]
    free = ", ".join(f"{k}={v:.4g}" for k, v in n["free_parameters"].items()) or "-"
    if n["rms"] is None:
        return f"| {n['path']} | {n['signal']} | 0 | - | - | - | - | {free} |"
    band = f"{worst['region']} ({worst['rms']:.3g} {unit})" if worst else "-"
    return (f"| {n['path']} | {n['signal']} | {n['samples']} | {n['bias']:+.3g} {unit} | {n['rms']:.3g} {unit} | {band} | "
            f"{n['rms_extended']:.3g} {unit} | {free} |")


def envelope(t_s, y, bins=PLOT_BINS):
    """(t, y) to plot: the series, or the min and max of ``bins`` bins."""
    if y.size <= 2 * bins:
        return t_s, y
    k = y.size // bins
    rows = y[: bins * k].reshape(bins, k)
    t_mid = t_s[: bins * k].reshape(bins, k).mean(axis=1)
    return np.repeat(t_mid, 2), np.column_stack([rows.min(axis=1), rows.max(axis=1)]).ravel()


def write_model(analysis, path):
    """Write the extended model as a plant model TOML (``--model``)."""
    doc = {}
    for key, value in plant_overrides(analysis.extended).items():
        section, name = key.split(".")
        doc.setdefault(section, {})[name] = value
    write_toml(path, doc)


def write_human(analysis, report, directory):
    """Write report.md with one PNG per submodel into ``directory``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    directory = output_dir(directory)
    lines = summary_lines(report) + feedforward_section(feedforward_table(report), directory, plt)
    for name, sub in analysis.submodels.items():
        plot_submodel(plt, analysis, report, name, sub, directory / f"{name}.png")
        lines += ["", f"## Submodel {name} ({sub.signal})", "", f"![{name}]({name}.png)"]
    write_text(directory / "report.md", "\n".join(lines) + "\n")


def summary_lines(report) -> list:
    """Markdown lines from the title to the unexplained residuals."""
    lines = [f"# Model discrepancy analysis: {report['source']}", "",
             f"{report['samples']} samples at {report['sample_rate_hz']:.4g} Hz; held-out figures by "
             f"{report['validation']}.", ""]
    lines += [f"- {r['role']} record: {r['source']} ({r['samples']} samples)" for r in report["records"]]
    lines += [f"- warning: {w}" for w in report["warnings"]]
    lines += ["", "## Paths checked", ""] + coverage_lines(report)
    lines += ["", "## What the nominal model gets wrong", "",
              "Residual (measured - nominal model, its free parameters fitted) over the samples each path is judged on.",
              "", "| path | signal | samples | bias | RMS | worst speed band (RMS) | RMS after the named causes | "
              "free parameters fitted |", "|---|---|---|---|---|---|---|---|"]
    lines += [nominal_row(n) for n in report["nominal_errors"]]
    lines += ["", "## Named causes", "", f"Held-out figures by {report['validation']}.", ""]
    if any("net_of_input_noise" in e["gain"]["heldout"] for e in report["effects"]):
        lines += ["Net: the held-out gain less the share that the logged inputs' white noise adds to each model's "
                  "error (a log too slow for the ECU's noisy duty holds each noisy sample for a whole interval, and a "
                  "smoother prediction passes less of it); an effect is supported only if it gains both ways.", ""]
    lines += ["| effect | signal | supported | confidence | parameters | held-out MSE before -> after | held-out gain |",
              "|---|---|---|---|---|---|---|"]
    for e in report["effects"]:
        h = e["gain"]["heldout"]
        params = ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else
                           f"{k}: {len(v)} bins, below" if isinstance(v, list) else f"{k}={v}"
                           for k, v in e["parameters"].items())
        lines.append(f"| {e['name']} | {e['signal']} | {'yes' if e['supported'] else 'no'} | {e['confidence']:.3f} | "
                     f"{params} | {h['before']:.4g} -> {h['after']:.4g} | {h['relative_gain']:.1%}{net_gain(h)} |")
    lines += ["", "## Model structure", ""]
    lines += [f"- {structure_line(m, report['effects'])}"
              for m in report[MODEL_STRUCTURE]] or ["- every checked submodel explains at least half of its output"]
    lines += ["", "## Unexplained", ""]
    lines += [f"- {u['signal']}: residual not white (Ljung-Box p={u['ljung_box_p']:.2g}), dominant {u['dominant_hz']:.3g} Hz, "
              f"most correlated with {u['most_correlated']}" for u in report["unexplained"]] or ["- nothing: residuals are white"]
    return lines


def feedforward_section(table, directory, plt) -> list:
    """Markdown of the feedforward corrections (% duty per node) and feedforward.png."""
    if not table:
        return []
    lines = ["", "## Feedforward corrections", "", "![feedforward](feedforward.png)", "",
              "| N (rpm) | p_ref (kPa) | correction (% duty) | 95 % interval (±) | samples (s) | status |",
              "|---|---|---|---|---|---|"]
    lines += [f"| {N:.0f} | {p:.0f} | {c:+.2f} | {ci:.2f} | {n:.1f} | {note} |" for N, p, c, ci, n, note in table]
    fig, ax = plt.subplots(figsize=(8, 4))
    for p_ref in sorted({row[1] for row in table}):
        rows = [r for r in table if r[1] == p_ref]
        ax.errorbar([r[0] for r in rows], [r[2] for r in rows], yerr=[r[3] for r in rows], marker="o", capsize=3,
                    label=f"p_ref {p_ref:.0f} kPa")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("N (rpm)")
    ax.set_ylabel("feedforward correction (% duty)")
    ax.legend(loc="best")
    fig.tight_layout()
    save_figure(fig, directory / "feedforward.png", dpi=90)
    plt.close(fig)
    return lines


def plot_submodel(plt, analysis, report, name, sub, path):
    """PNG of one submodel: measured vs nominal and extended, residuals, mean residual per input decile."""
    t = sub.data["t"]
    fig, axes = plt.subplots(3, 1, figsize=(10, 8))
    nominal, extended = sub.predict(analysis.fitted), sub.predict(analysis.extended)
    axes[0].plot(*envelope(t, sub.data[sub.signal]), lw=0.6, label="measured")
    axes[0].plot(*envelope(t, nominal), lw=0.8, label="nominal")
    axes[0].plot(*envelope(t, extended), lw=0.8, label="extended")
    axes[0].set_ylabel(sub.signal)
    axes[0].legend(loc="upper right")
    axes[1].plot(*envelope(t, sub.data[sub.signal] - nominal), lw=0.5, label="nominal")
    axes[1].plot(*envelope(t, sub.data[sub.signal] - extended), lw=0.5, label="extended")
    axes[1].set_ylabel("residual")
    axes[1].set_xlabel("t (s)")
    axes[1].legend(loc="upper right")
    first = sub.inputs[0]
    for label, key in (("nominal", "before"), ("extended", "after")):
        curve = report["residuals"][name][key]["against_input"][first]
        axes[2].plot(curve["x"], curve["mean"], marker="o", label=label)
    axes[2].set_xlabel(f"{first} (decile centres)")
    axes[2].set_ylabel("mean residual")
    axes[2].legend(loc="upper right")
    fig.tight_layout()
    save_figure(fig, path, dpi=90)
    plt.close(fig)
