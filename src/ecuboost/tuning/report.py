"""The tune report: a markdown file with tables and matplotlib PNGs (step and model per speed, closed-loop steps)."""

from pathlib import Path

import numpy as np

from ecuboost.jsonfile import write_json
from ecuboost.tuning import feedforward, rules, verify


def _fmt(value, digits=3):
    """Format a number for a table cell ('–' for None or NaN)."""
    if value is None or (isinstance(value, float) and not np.isfinite(value)):
        return "–"
    return f"{value:.{digits}g}" if isinstance(value, float) else str(value)


def _table(header, rows):
    """A markdown table from a header list and rows of cells."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(_fmt(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def _plot_steps(result, path):
    """Plot the logged duty steps of one speed with the identified models; save a PNG at ``path``."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(result.steps), figsize=(5 * len(result.steps), 3.2), squeeze=False)
    for ax, data in zip(axes[0], result.steps):
        ax.plot(data["t"], data["p_ic"], ".", ms=2, label="measured p_ic")
        match = [r for r in result.identified if r.u0_pct == data["wg_dc"][0] and r.u1_pct == data["wg_dc"][-1]]
        if match:
            r = match[0]
            ax.plot(data["t"], r.response(data["t"]), "-", lw=1.2,
                    label=f"K={r.K:.3g} ζ={r.zeta:.3g} T={r.T:.3g} s θ={r.delay_s:.3g} s")
        ax.set_title(data.source, fontsize=9)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("p_ic [kPa]")
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _plot_closed_loop(cases, path):
    """Plot the closed-loop reference steps of ``cases`` (one panel per speed); save a PNG at ``path``."""
    import matplotlib.pyplot as plt

    cols = 4
    rows = (len(cases) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 2.8 * rows), squeeze=False)
    for ax in axes.flat[len(cases):]:
        ax.axis("off")
    for ax, case in zip(axes.flat, cases):
        run = verify.simulate(case)
        ax.plot(run["t"], run["p_ref"], "k--", lw=1, label="p_ref")
        ax.plot(run["t"], run["p_ic"], lw=1.2, label="p_ic")
        ax2 = ax.twinx()
        ax2.plot(run["t"], run["wg_dc"], color="tab:gray", lw=0.8)
        ax2.set_ylim(0, 100)
        ax2.set_ylabel("duty [%]", fontsize=7)
        ax.set_title(f"{case.N_rpm:.0f} rpm", fontsize=9)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("kPa")
    axes.flat[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _identification_table(outcome):
    """Rows N, K, zeta, T, delay, NRMSE, Kp, Ki, Kd, Tf per speed."""
    rows = []
    for r, g in zip(outcome.speeds, outcome.gains()):
        m = r.model
        nrmse = max(i.nrmse for i in r.identified)
        rows.append([f"{r.N_rpm:.0f}", m["K"], m["zeta"], m["T"], m["delay_s"], nrmse, g.Kp, g.Ki, g.Kd, g.Tf,
                     f"{len(r.identified)}/{len(r.steps)}"])
    return _table(["N [rpm]", "K [kPa/%]", "ζ", "T [s]", "delay [s]", "NRMSE", "Kp [%/kPa]", "Ki [%/(kPa s)]",
                   "Kd [% s/kPa]", "Tf [s]", "steps used"], rows)


def _steps_table(outcome):
    """Rows per identified step: speed, duty step, K, zeta, T, delay with 95 % intervals, NRMSE, thesis estimate."""
    def ci(r, name):
        """Value and 95 % interval of parameter ``name`` of identification ``r`` as text."""
        lo, hi = r.ci[name]
        return f"{getattr(r, name):.3g} [{lo:.3g}, {hi:.3g}]"

    rows = [[f"{s.N_rpm:.0f}", f"{r.u0_pct:.1f} → {r.u1_pct:.1f}", ci(r, "K"), ci(r, "zeta"), ci(r, "T"),
             ci(r, "delay_s"), r.nrmse, f"{r.thesis['K']:.3g}, {r.thesis['zeta']:.3g}, {r.thesis['T']:.3g}"]
            for s in outcome.speeds for r in s.identified]
    return _table(["N [rpm]", "duty [%]", "K [kPa/%] (95 %)", "ζ (95 %)", "T [s] (95 %)", "delay [s] (95 %)",
                   "NRMSE", "thesis 3.2.1: K, ζ, T"], rows)


def _pair(rows, N, key="overshoot_kPa", mark_oscillation=False, plant=verify.NOMINAL):
    """Table cell 'up / down' of metric ``key`` at speed ``N`` on ``plant`` (~ marks a step still oscillating)."""
    cells = []
    for direction in verify.DIRECTIONS:
        row = rows.at(N, direction, plant)
        cells.append(_fmt(row[key]) + (" ~" if mark_oscillation and row["oscillating"] else ""))
    return " / ".join(cells)


def _verification_table(outcome):
    """Rows of the final verification per speed and step direction: overshoot, rise, settling, error, oscillation."""
    rows = []
    for r in outcome.speeds:
        for direction in verify.DIRECTIONS:
            v = outcome.nominal.at(r.N_rpm, direction)
            step = f"{v['r0_kPa']:g} → {v['r1_kPa']:g}"
            rows.append([f"{r.N_rpm:.0f}", step, v["overshoot_kPa"], v["rise_s"], v["settling_s"],
                         v["steady_error_kPa"], "yes" if v["oscillating"] else "no",
                         "yes" if rules.acceptable([v]) else "**no**"])
    return _table(["N [rpm]", "p_ref step [kPa]", "overshoot [kPa]", "rise 10–90 % [s]", "settling ±5 % [s]",
                   "error at end [kPa]", "oscillating",
                   f"≤ {rules.OVERSHOOT_TARGET_KPA:g} kPa, not oscillating"], rows)


def _lambda_section(outcome, study, speeds):
    """Markdown of the λ study: overshoot up / down per speed and λ, the choice overall and per speed."""
    by_lambda = dict(zip(study.candidates, study.rows))
    rows = [[lam] + [_pair(rows, r.N_rpm) for r in outcome.speeds] + [rules.worst(rows)]
            for lam, rows in sorted(by_lambda.items())]
    per_speed = [rules.choose_lambda({lam: rows.select(N_rpm=r.N_rpm) for lam, rows in by_lambda.items()})
                 for r in outcome.speeds]
    rows.append(["smallest λ here"] + [_fmt(lam) for lam in per_speed] + [""])
    return ["## λ selection", "",
            f"Overshoot [kPa] of the reference steps up / down per speed and λ (schedule off). Rule: the smallest "
            f"λ whose largest overshoot is at most {rules.OVERSHOOT_TARGET_KPA:g} − {rules.LAMBDA_MARGIN_KPA:g} "
            f"kPa with no oscillation. Selected: **{_fmt(study.chosen)} s**; calibration uses "
            f"λ = {outcome.lam_s:g} s.", "", _table(["λ [s]"] + speeds + ["max"], rows), ""]


def _speed_rows(outcome, off, candidate_rows, mark_oscillation=False):
    """Table rows per speed: overshoot [kPa] and rise [s] up / down without, then with each candidate."""
    rows = []
    for r in outcome.speeds:
        row = [f"{r.N_rpm:.0f}"]
        for rows_of in (off, *candidate_rows):
            row += [_pair(rows_of, r.N_rpm, mark_oscillation=mark_oscillation), _pair(rows_of, r.N_rpm, "rise_s")]
        rows.append(row)
    return rows


def _schedule_section(outcome, sc):
    """Markdown of the Kp-schedule study: candidates with their effect, overshoot and rise up / down per speed."""
    effect_rows = [[c["e1"], c["e2"], c["kp_beta"], 100 * e["rise_gain"], e["overshoot_cost_kPa"],
                    e["excess_change_kPa"]] for c, e in zip(sc.candidates, sc.effects)]
    header = ["N [rpm]", "off: overshoot [kPa]", "off: rise [s]"]
    for c in sc.candidates:
        header += [f"e2 = {c['e2']:g}: overshoot", "rise"]
    rows = _speed_rows(outcome, sc.baseline, sc.rows)
    adopted = "none (schedule off)" if sc.chosen is None else f"e2 = {sc.chosen['e2']:g} kPa"
    return ["## Kp schedule (section 4.2.1)", "",
            "Each candidate's kp_beta makes the P term alone saturate the duty at |e| = e2 at every speed. "
            "Each runs both reference steps on the nominal plant and on the plant variations below. "
            "Adopted: the candidate that most reduces the total overshoot beyond the target (sum over speeds, "
            "directions and plants), makes no step oscillate that did not without the schedule, "
            f"without lengthening the rise time by more than {100 * rules.SCHEDULE_MAX_SLOWDOWN:g} % on average: "
            f"**{adopted}**.", "",
            _table(["e1 [kPa]", "e2 [kPa]", "kp_beta", "rise-time gain [%]", "worst-overshoot cost [kPa]",
                    "change of overshoot beyond target [kPa]"], effect_rows), "",
            "Overshoot and rise time, up / down:", "", _table(header, rows), ""]


def _band_section(outcome, b):
    """Markdown of the integrator-band study: candidates with their effect, overshoot and rise up / down per speed."""
    effect_rows = [[band, 100 * e["up_rise_gain"], 100 * e["rise_gain"], e["worst_kPa"],
                    "yes" if e["meets_target"] else "no", e["excess_kPa"], e["iae_kPa_s"], e["oscillating"],
                    e["unsettled"]] for band, e in zip(b.candidates, b.effects)]
    header = ["N [rpm]", "none: overshoot [kPa]", "none: rise [s]"]
    for band in b.candidates:
        header += [f"{band:g} kPa: overshoot", "rise"]
    rows = _speed_rows(outcome, b.baseline, b.rows, mark_oscillation=True)
    adopted = "none" if b.chosen is None else f"i_band_kPa = {b.chosen:g} kPa"
    return ["## Integrator band", "",
            "`[pid] i_band_kPa`: the integral runs only while |e| ≤ band. With a right feedforward the integral "
            "of the error over a step returns to ≈ 0, so the area collected during the plant-limited rise comes "
            "back as overshoot; holding the integral on large errors removes that area. Each candidate runs both "
            "reference steps on the nominal plant and on the plant variations. Admissible: less overshoot beyond "
            "the target than without a band (sum over speeds, directions and plants), the mean rise time of the "
            f"nominal up steps at most {100 * rules.BAND_MAX_SLOWDOWN:g} % longer, no step oscillating or "
            "unsettled (never within ±5 %: an error beyond the band, after a feedforward error or an overshoot, "
            "is never integrated away) that was not "
            "without the band. Adopted among those: meeting the target on the nominal plant first, then the least "
            f"overshoot beyond the target over all plants, then the least IAE: **{adopted}**.", "",
            _table(["band [kPa]", "up-step rise gain [%]", "rise gain, all steps [%]", "worst overshoot [kPa]",
                    "meets target, none oscillating", "overshoot beyond target, all plants [kPa]",
                    "IAE, all plants [kPa s]",
                    "new oscillating", "new unsettled"], effect_rows), "",
            "Overshoot [kPa] and rise time [s], up / down, nominal plant (~ still oscillating at the end):", "",
            _table(header, rows), ""]


def _ff_section(outcome, study, speeds):
    """Markdown of the feedforward-error study (up steps): overshoot and settling tables, degradation limits."""
    nominal = outcome.nominal.select(direction="up")
    by_error = sorted(zip(study.candidates + [0.0], study.rows + [nominal]), key=lambda pair: pair[0])

    def grid(key):
        """Table rows of metric ``key``: one per FF error, one column per speed."""
        return [[f"{100 * e:+.0f} %"] + [rows.at(r.N_rpm, "up")[key] for r in outcome.speeds] for e, rows in by_error]

    limits = rules.ff_error_limits(study.candidates, study.rows, nominal)
    limit_rows = []
    for r in outcome.speeds:
        u0, u1 = feedforward.duty_for_boost(r.duties_pct, r.boost_kPa, [r.r0_kPa, r.r1_kPa])
        limit_rows.append([f"{r.N_rpm:.0f}", u1 - u0] + [None if e is None else f"{100 * e:+.0f} % ({e * (u1 - u0):+.2g} %)"
                                                         for e in limits[r.N_rpm, "up"]])
    return ["## Feedforward error (section 4.2)", "",
            "The feedforward step of the up reference step scaled by 1 + error at every speed. Too small a step "
            "(negative) leaves the integrator to raise its level: slow approach; too large a step (positive) "
            "makes it lower its level: more overshoot.", "",
            "Overshoot [kPa]:", "", _table(["FF step error"] + speeds, grid("overshoot_kPa")), "",
            "Settling time ±5 % [s]:", "", _table(["FF step error"] + speeds, grid("settling_s")), "",
            f"Where the response degrades (overshoot more than {rules.DEGRADED_OVERSHOOT_KPA:g} kPa above the "
            f"nominal one, or settling more than {rules.DEGRADED_SETTLING:g} times slower), as a fraction of the "
            "feedforward step and in duty (the thesis saw 7–8 % duty, ≈ 25 % of the step):", "",
            _table(["N [rpm]", "FF duty step [%]", "degrades below", "degrades above"], limit_rows), ""]


def _variation_section(outcome, speeds):
    """Markdown of the plant-variation study: overshoot up / down per speed and plant."""
    rows = [[name] + [_pair(outcome.final, r.N_rpm, mark_oscillation=True, plant=name) for r in outcome.speeds]
            for name in verify.PLANTS]
    return ["## Plant variations", "",
            "Overshoot [kPa] up / down of the final calibration on plants that differ from the one it was tuned on "
            "(~ marks a step still oscillating at the end).", "", _table(["plant"] + speeds, rows), ""]


def _study_sections(outcome):
    """Markdown sections of the studies that were run."""
    s, out = outcome.studies, []
    speeds = [f"{r.N_rpm:.0f}" for r in outcome.speeds]
    if "lambda" in s:
        out += _lambda_section(outcome, s["lambda"], speeds)
    if "schedule" in s:
        out += _schedule_section(outcome, s["schedule"])
    if "i_band" in s:
        out += _band_section(outcome, s["i_band"])
    if "ff_error" in s:
        out += _ff_section(outcome, s["ff_error"], speeds)
    if len(outcome.final.select(plant=verify.NOMINAL)) < len(outcome.final):
        out += _variation_section(outcome, speeds)
    return out


def write_report(outcome, directory, calibration_path):
    """Write report.md, results.json and the PNGs of ``outcome`` into ``directory``; return the report path."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    lines = ["# Boost controller tune", "",
             f"Calibration: `{Path(calibration_path).name}`; λ = {outcome.lam_s:g} s; Kp schedule "
             f"e1 = {outcome.schedule['e1']:g} kPa, e2 = {outcome.schedule['e2']:g} kPa, "
             f"kp_beta = {outcome.schedule['kp_beta']:g}; integrator band "
             f"{'none' if outcome.i_band_kPa is None else format(outcome.i_band_kPa, 'g') + ' kPa'}.", "",
             "## Identified models and IMC-PID gains (eq. 3.2, 3.3)", "",
             "Mean of the accepted up and down duty steps (denominator coefficients T², 2Tζ averaged).", "",
             _identification_table(outcome), "",
             *[f"- {N:.0f} rpm not tuned: {reason}" for N, reason in outcome.skipped], "",
             "Each step: least-squares fit with dead time (95 % intervals) and the thesis' hand estimate "
             "(no dead time, T from the peak time).", "", _steps_table(outcome), "",
             "## Verification: closed-loop reference steps", "",
             f"Target overshoot ≈ {rules.OVERSHOOT_TARGET_KPA:g} kPa, no sustained oscillation.", "",
             _verification_table(outcome), "", "![closed-loop steps](closed_loop.png)", ""]
    lines += _study_sections(outcome)
    lines += ["## Duty steps and identified models", ""]
    for r in outcome.speeds:
        name = f"step_{r.N_rpm:.0f}rpm.png"
        _plot_steps(r, directory / name)
        lines += [f"### {r.N_rpm:.0f} rpm", "", f"Active region {r.active_pct[0]:.1f}–{r.active_pct[1]:.1f} % duty.",
                  *[f"- rejected: {reason}" for reason in r.rejected], "", f"![{r.N_rpm:.0f} rpm]({name})", ""]
    cases = verify.speed_cases(outcome.speeds, outcome.calibration, outcome.plant_file, directions=("up",))
    _plot_closed_loop(cases, directory / "closed_loop.png")
    path = directory / "report.md"
    path.write_text("\n".join(lines) + "\n")
    write_json(results_dict(outcome), directory / "results.json", indent=1)
    return path


def results_dict(outcome):
    """JSON-ready summary: per speed model, gains, identifications and verification; the studies; timings."""
    speeds = []
    for r, g in zip(outcome.speeds, outcome.gains()):
        v = {d: outcome.nominal.at(r.N_rpm, d) for d in verify.DIRECTIONS}
        speeds.append({"N_rpm": r.N_rpm, "model": r.model, "gains": vars(g), "verification": v,
                       "r0_kPa": r.r0_kPa, "r1_kPa": r.r1_kPa, "active_pct": list(r.active_pct),
                       "identified": [i.to_dict() for i in r.identified], "rejected": r.rejected})
    studies = {name: study.to_dict() for name, study in outcome.studies.items()}
    return {"lambda_s": outcome.lam_s, "schedule": outcome.schedule, "i_band_kPa": outcome.i_band_kPa, "speeds": speeds,
            "skipped": [{"N_rpm": N, "reason": reason} for N, reason in outcome.skipped], "studies": studies,
            "final": outcome.final.to_list(), "timings_s": outcome.timings_s}
