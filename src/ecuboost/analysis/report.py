"""Analysis report: JSON (effects, unexplained, coverage), a markdown page with PNG plots, the extended model TOML."""

from pathlib import Path

from ecuboost.analysis import residuals
from ecuboost.analysis.model import plant_overrides
from ecuboost.jsonfile import plain
from ecuboost.tomlfile import write_toml



def unexplained(analysis):
    """Residual structure left after the extension: per non-white signal, dominant frequency and top correlate."""
    out = []
    for sub in analysis.submodels.values():
        stats = residuals.summary(sub, analysis.extended)
        if stats["whiteness"]["white"]:
            continue
        xc = stats["cross_correlation"]
        top = max(xc, key=lambda n: abs(xc[n]["corr"])) if xc else None
        out.append({"signal": sub.signal, "submodel": sub.name, "rms": stats["rms"],
                    "ljung_box_p": stats["whiteness"]["p_value"],
                    "predictable_share": stats["whiteness"]["predictable_share"], "dominant_hz": stats["dominant_hz"],
                    "most_correlated": top, "correlation": xc[top]["corr"] if top else None})
    return out


def build_report(analysis, data):
    """The JSON-ready report dict: effects (ranked), unexplained, coverage, residuals before/after, warnings."""
    effects = []
    for f in sorted(analysis.findings, key=lambda f: (not f.supported, -f.gain["heldout"]["relative_gain"])):
        effects.append({"name": f.name, "signal": f.signal, "supported": f.supported,
                        "confidence": f.confidence, "parameters": f.parameters, "evidence": f.evidence,
                        "gain": f.gain})
    coverage = {name: {"checked": True, "signal": sub.signal, "inputs": list(sub.inputs)}
                for name, sub in analysis.submodels.items()}
    for name, absent in analysis.missing.items():
        coverage[name] = {"checked": False, "missing_columns": absent}
    before_after = {}
    for name, sub in analysis.submodels.items():
        before_after[name] = {"before": residuals.summary(sub, analysis.fitted),
                              "after": residuals.summary(sub, analysis.extended)}
    return plain({"source": data.source, "samples": len(data), "sample_rate_hz": round(data.fs_hz, 6),
                  "warnings": data.warnings, "frames": data.frames, "effects": effects,
                  "unexplained": unexplained(analysis), "coverage": coverage, "residuals": before_after})


def write_model(analysis, path):
    """Write the extended model as a plant model TOML (sections/keys of the plant file) for ``ecuboost sim --model``."""
    doc = {}
    for key, value in plant_overrides(analysis.extended).items():
        section, name = key.split(".")
        doc.setdefault(section, {})[name] = value
    write_toml(path, doc)


def write_human(analysis, report, directory):
    """Write report.md with one PNG per submodel (measured vs models, residuals, residual vs input) into ``directory``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    lines = [f"# Model discrepancy analysis: {report['source']}", "",
             f"{report['samples']} samples at {report['sample_rate_hz']:.4g} Hz.", ""]
    lines += [f"- warning: {w}" for w in report["warnings"]]
    lines += ["", "## Effects", "", "| effect | signal | supported | confidence | parameters | held-out MSE before -> after |",
              "|---|---|---|---|---|---|"]
    for e in report["effects"]:
        h = e["gain"]["heldout"]
        params = ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in e["parameters"].items())
        lines.append(f"| {e['name']} | {e['signal']} | {'yes' if e['supported'] else 'no'} | {e['confidence']:.3f} | "
                     f"{params} | {h['before']:.4g} -> {h['after']:.4g} |")
    lines += ["", "## Unexplained", ""]
    lines += [f"- {u['signal']}: residual not white (Ljung-Box p={u['ljung_box_p']:.2g}), dominant {u['dominant_hz']:.3g} Hz, "
              f"most correlated with {u['most_correlated']}" for u in report["unexplained"]] or ["- nothing: residuals are white"]
    lines += ["", "## Coverage", ""]
    lines += [f"- {name}: {info}" for name, info in report["coverage"].items()]
    for name, sub in analysis.submodels.items():
        t = sub.data["t"]
        fig, axes = plt.subplots(3, 1, figsize=(10, 8))
        axes[0].plot(t, sub.data[sub.signal], lw=0.6, label="measured")
        axes[0].plot(t, sub.predict(analysis.fitted), lw=0.8, label="nominal")
        axes[0].plot(t, sub.predict(analysis.extended), lw=0.8, label="extended")
        axes[0].set_ylabel(sub.signal)
        axes[0].legend(loc="upper right")
        axes[1].plot(t, sub.residual(analysis.fitted), lw=0.5, label="nominal")
        axes[1].plot(t, sub.residual(analysis.extended), lw=0.5, label="extended")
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
        fig.savefig(directory / f"{name}.png", dpi=90)
        plt.close(fig)
        lines += ["", f"## Submodel {name} ({sub.signal})", "", f"![{name}]({name}.png)"]
    (directory / "report.md").write_text("\n".join(lines) + "\n")
