"""The tune report: markdown with tables and PNGs."""

from pathlib import Path

from ecuboost.atomicfile import output_dir, write_text
from ecuboost.jsonfile import write_json
from ecuboost.tuning import feedforward, limit as limit_mod, pipeline, rules, ruletext, studies as plans, verify
from ecuboost.tuning.adaptation_report import adaptation_section
from ecuboost.tuning.markdown import error_grid, fmt, table
from ecuboost.tuning.plots import plot_closed_loop, plot_steps
from ecuboost.tuning.verify import NOMINAL


def _identification_table(outcome):
    """Rows per speed: model and gains."""
    rows = []
    for r, g in zip(outcome.speeds, outcome.gains()):
        m = r.model
        nrmse = max(i.nrmse for i in r.identified)
        rows.append([f"{r.N_rpm:.0f}", m["K"], m["zeta"], m["T"], m["delay_s"], nrmse, g.Kp, g.Ki, g.Kd, g.Tf,
                     f"{len(r.identified)}/{len(r.steps)}"])
    return table(["N [rpm]", "K [kPa/%]", "ζ", "T [s]", "delay [s]", "NRMSE", "Kp [%/kPa]", "Ki [%/(kPa s)]",
                   "Kd [% s/kPa]", "Tf [s]", "steps used"], rows)


def _steps_table(outcome):
    """Rows per identified step with 95 % intervals and the thesis estimate."""
    def ci(r, name):
        """Value and 95 % interval as text."""
        lo, hi = r.ci[name]
        return f"{getattr(r, name):.3g} [{lo:.3g}, {hi:.3g}]"

    rows = [[f"{s.N_rpm:.0f}", f"{r.u0_pct:.1f} → {r.u1_pct:.1f}", ci(r, "K"), ci(r, "zeta"), ci(r, "T"),
             ci(r, "delay_s"), r.nrmse, f"{r.thesis['K']:.3g}, {r.thesis['zeta']:.3g}, {r.thesis['T']:.3g}"]
            for s in outcome.speeds for r in s.identified]
    return table(["N [rpm]", "duty [%]", "K [kPa/%] (95 %)", "ζ (95 %)", "T [s] (95 %)", "delay [s] (95 %)",
                   "NRMSE", "thesis 3.2.1: K, ζ, T"], rows)


def _pair(rows, N, key="overshoot_kPa", mark_oscillation=False, plant=verify.NOMINAL):
    """'up / down' cell of ``key`` at ``N`` (~: oscillating)."""
    cells = []
    for direction in verify.DIRECTIONS:
        row = rows.at(N, direction, plant)
        cells.append(fmt(getattr(row, key)) + (" ~" if mark_oscillation and row.oscillating else ""))
    return " / ".join(cells)


def _verification_table(outcome):
    """Final verification rows per speed and direction."""
    rows = []
    for r in outcome.speeds:
        for direction in verify.DIRECTIONS:
            v = outcome.nominal.at(r.N_rpm, direction)
            step = f"{v.r0_kPa:g} → {v.r1_kPa:g}"
            rows.append([f"{r.N_rpm:.0f}", step, v.overshoot_kPa, v.rise_s, v.settling_s,
                         v.steady_error_kPa, "yes" if v.oscillating else "no",
                         "yes" if rules.acceptable([v]) else "**no**"])
    return table(["N [rpm]", "p_ref step [kPa]", "overshoot [kPa]", "rise 10–90 % [s]", "settling ±5 % [s]",
                   "error at end [kPa]", "oscillating",
                   f"≤ {rules.OVERSHOOT_TARGET_KPA:g} kPa, not oscillating"], rows)


def _lambda_section(outcome, study, speeds):
    """Markdown of the λ study: overshoot (kPa) per speed and λ, the choice."""
    by_lambda = dict(zip(study.candidates, study.rows))
    rows = [[lam] + [_pair(rows, r.N_rpm) for r in outcome.speeds] + [rules.worst(rows)]
            for lam, rows in sorted(by_lambda.items())]
    per_speed = [rules.choose_lambda({lam: rows.select(N_rpm=r.N_rpm) for lam, rows in by_lambda.items()})
                 for r in outcome.speeds]
    rows.append(["smallest λ here"] + [fmt(lam) for lam in per_speed] + [""])
    return ["## λ selection", "",
            f"Overshoot [kPa] of the reference steps up / down per speed and λ (schedule off). Rule: {ruletext.LAMBDA}. "
            f"Selected: **{fmt(study.chosen)} s**; calibration uses "
            f"λ = {outcome.lam_s:g} s.", "", table(["λ [s]"] + speeds + ["max"], rows), ""]


def _speed_rows(outcome, off, candidate_rows, mark_oscillation=False):
    """Per speed: overshoot (kPa) and rise (s) without, then per candidate."""
    rows = []
    for r in outcome.speeds:
        row = [f"{r.N_rpm:.0f}"]
        for rows_of in (off, *candidate_rows):
            row += [_pair(rows_of, r.N_rpm, mark_oscillation=mark_oscillation), _pair(rows_of, r.N_rpm, "rise_s")]
        rows.append(row)
    return rows


def _schedule_name(c):
    """Short name of a schedule candidate."""
    return f"e2 = {c['e2']:g}, {'symmetric' if c.get('kp_beta_neg', c['kp_beta']) == c['kp_beta'] else 'up only'}"


def _schedule_section(outcome, sc, speeds):
    """Markdown of the Kp-schedule study: effects, rise ratios to the limit, per-speed figures."""
    effect_rows = [[c["e1"], c["e2"], c["kp_beta"], c.get("kp_beta_neg", c["kp_beta"]), 100 * e.up_rise_gain,
                    None if e.rise_gain is None else 100 * e.rise_gain, e.overshoot_cost_kPa,
                    e.excess_change_kPa, e.oscillating, e.unsettled]
                   for c, e in zip(sc.candidates, sc.effects)]
    header = ["N [rpm]", "off: overshoot [kPa]", "off: rise [s]"]
    for c in sc.candidates:
        header += [f"{_schedule_name(c)}: overshoot", "rise"]
    rows = _speed_rows(outcome, sc.baseline, sc.rows, mark_oscillation=True)
    adopted = "none (schedule off)" if sc.chosen is None else _schedule_name(sc.chosen)
    out = ["## Kp schedule (section 4.2.1)", "",
           "Each candidate's kp_beta makes the P term alone saturate the duty at e = +e2 at every speed (boost "
           "below the reference: the spool-up); kp_beta_neg, the factor for negative errors, is the same "
           "(symmetric) or 1 (up only: the down steps keep Kp0). Each runs both reference steps on the nominal "
           "plant and on the plant variations, on the final calibration above (its integrator band and "
           f"feedforward adaptation), against that calibration without the schedule. {ruletext.SCHEDULE}: "
           f"**{adopted}**. A candidate the nominal plant already rules out (no up-step gain, more overshoot or a "
           "new unsettled step there) does not run on the variations: its cost and unsettled steps are the nominal "
           "plant's, – marks the columns over all plants.", "",
           table(["e1 [kPa]", "e2 [kPa]", "kp_beta", "kp_beta_neg", "up-step rise gain [%]",
                   "rise gain, all steps [%]", "worst-overshoot cost [kPa]",
                   "change of overshoot beyond target [kPa]", "new oscillating", "new unsettled"], effect_rows), ""]
    if "limit" in outcome.studies:
        limit = outcome.studies["limit"].rows[0]
        ratio_rows = []
        for rows_of in (sc.baseline, *sc.rows):
            ratios = limit_mod.rise_ratios(limit, rows_of, NOMINAL)
            ratio_rows.append([ratios[r.N_rpm] for r in outcome.speeds])
        names = ["off"] + [_schedule_name(c) for c in sc.candidates]
        out += ["Up-step rise time (10–90 %) as a ratio to the physical limit, nominal plant:", "",
                table(["schedule"] + speeds, [[name] + row for name, row in zip(names, ratio_rows)]), ""]
    return out + ["Overshoot [kPa] and rise time [s], up / down, nominal plant (~ still oscillating at the end):",
                  "", table(header, rows), ""]


def _limit_section(outcome, study):
    """Markdown of the physical limit and the final rise time's ratio to it."""
    limit = study.rows[0]
    ratios = limit_mod.rise_ratios(limit, outcome.nominal)
    rows = [[f"{row.N_rpm:.0f}", f"{row.r0_kPa:g} → {row.r1_kPa:g}", row.u_hi_s, row.u_ff_pct,
             row.rise_s, row.overshoot_kPa, outcome.nominal.at(row.N_rpm, "up").rise_s,
             ratios[row.N_rpm]] for row in limit]
    return ["## Physical limit of the up step", "",
            "The fastest up step the actuator allows: from the same closed-loop start as the verification, duty "
            f"held at u_hi = {outcome.calibration['pid']['u_hi']:g} % from the step until the measured p_ic reaches "
            "the new reference (checked every controller tick), then the feedforward duty of the new reference. "
            "Where the feedforward duty of r1 already shuts the wastegate (at or beyond the top of the active "
            "region), u_hi adds nothing and the limit is the plant's own spool-up.", "",
            table(["N [rpm]", "p_ref step [kPa]", "time at u_hi [s]", "then FF duty [%]", "limit rise 10–90 % [s]",
                    "limit overshoot [kPa]", "final calibration rise [s]", "ratio to the limit"], rows), ""]


def _band_section(outcome, b):
    """Markdown of the integrator-band study: effects, overshoot (kPa) and rise (s) per speed."""
    effect_rows = [[band, 100 * e.up_rise_gain, 100 * e.rise_gain, e.worst_kPa,
                    "yes" if e.meets_target else "no", e.excess_kPa, e.iae_kPa_s, e.oscillating,
                    e.unsettled] for band, e in zip(b.candidates, b.effects)]
    header = ["N [rpm]", "none: overshoot [kPa]", "none: rise [s]"]
    for band in b.candidates:
        header += [f"{band:g} kPa: overshoot", "rise"]
    rows = _speed_rows(outcome, b.baseline, b.rows, mark_oscillation=True)
    adopted = "none" if b.chosen is None else f"i_band_kPa = {b.chosen:g} kPa"
    return ["## Integrator band", "",
            "`[pid] i_band_kPa`: the integral runs only while |e| ≤ band. With a right feedforward the integral "
            "of the error over a step returns to ≈ 0, so the area collected during the plant-limited rise comes "
            "back as overshoot; holding the integral on large errors removes that area. Each candidate runs both "
            f"reference steps on the nominal plant and on the plant variations. {ruletext.BAND}: **{adopted}**.", "",
            table(["band [kPa]", "up-step rise gain [%]", "rise gain, all steps [%]", "worst overshoot [kPa]",
                    "meets target, none oscillating", "overshoot beyond target, all plants [kPa]",
                    "IAE, all plants [kPa s]",
                    "new oscillating", "new unsettled"], effect_rows), "",
            "Overshoot [kPa] and rise time [s], up / down, nominal plant (~ still oscillating at the end):", "",
            table(header, rows), ""]


def _ff_section(outcome, study, speeds):
    """Markdown of the feedforward-error study (first up steps): tables and degradation limits."""
    rows, errors = study.all_rows(), sorted(study.candidates)
    speeds_rpm = [r.N_rpm for r in outcome.speeds]
    exact = rows.select(ff_error=0.0, repetition=1, direction="up")

    def metric(key):
        """``key`` of the first up step."""
        return lambda rows_of, N, e: getattr(rows_of.at(N, "up", ff_error=e), key)

    limits = rules.ff_error_limits([e for e in errors if e != 0.0], rows, exact)
    limit_rows = []
    for r in outcome.speeds:
        u0, u1 = feedforward.duty_for_boost(r.duties_pct, r.boost_kPa, [r.r0_kPa, r.r1_kPa])
        limit_rows.append([f"{r.N_rpm:.0f}", u1 - u0] + [None if e is None else f"{100 * e:+.0f} % ({e * (u1 - u0):+.2g} %)"
                                                         for e in limits[r.N_rpm, "up"]])
    return ["## Feedforward error (section 4.2)", "",
            "The feedforward step from the lower reference scaled by 1 + error at every speed, final calibration "
            "without adaptation; here the first up step of each case. Too small a step (negative) leaves the "
            "integrator to raise its level: slow approach; too large a step (positive) makes it lower its level: "
            "more overshoot.", "",
            "Overshoot [kPa]:", "", table(["FF step error"] + speeds, error_grid(rows, errors, speeds_rpm,
                                                                                  metric("overshoot_kPa"))), "",
            "Settling time ±5 % [s]:", "", table(["FF step error"] + speeds, error_grid(rows, errors, speeds_rpm,
                                                                                        metric("settling_s"))), "",
            f"Where the response degrades ({ruletext.DEGRADED}), as a fraction of the "
            "feedforward step and in duty (the thesis saw 7–8 % duty, ≈ 25 % of the step):", "",
            table(["N [rpm]", "FF duty step [%]", "degrades below", "degrades above"], limit_rows), ""]


def _speed_band_section(outcome, study):
    """Markdown of the per-speed band study at the speeds that missed the target."""
    rows = []
    for k, (c, effect) in enumerate(zip(study.candidates, study.effects)):
        for N, e in (effect or {}).items():
            rows.append([f"{N:.0f}", plans.band_text(c["i_band_kPa"]), f"{e.met} / {e.steps}", e.worst_kPa,
                         "yes" if e.reachable else "no", e.exact_degraded,
                         "**adopted**" if study.adopted.get(N) == k else ""])
    return ["## Integrator band per speed", "",
            "Where the adopted adaptation still misses its target at a speed (any step at "
            f"{ruletext.target_errors_text()} or with the exact feedforward "
            f"after repetition {plans.REPETITIONS}, an exact-feedforward step that misses it without adaptation, "
            "or one the adaptation degrades), each narrower band runs there, with the adaptation and without it. "
            "Where a speed's boost range is only a few kPa the reference step is smaller than the band: the "
            "band never holds the integral, which collects the area of the rise while the wastegate is already "
            "shut, and the adaptation learns that transient. Adopted per speed: the widest band meeting the "
            "target there (the wider the band, the larger a feedforward error the integral and the adaptation "
            f"still correct); `[pid] i_band_kPa` becomes a table over N: **{plans.band_text(outcome.i_band_kPa)}**.",
            "", table(["N [rpm]", "band", "steps meeting the target", "worst overshoot [kPa]",
                        "exact FF meets it without adaptation", "exact FF degraded", ""], rows), ""]


def _variation_section(outcome, speeds):
    """Markdown of the plant-variation study: overshoot (kPa) per speed and plant."""
    rows = [[name] + [_pair(outcome.final, r.N_rpm, mark_oscillation=True, plant=name) for r in outcome.speeds]
            for name in verify.PLANTS]
    return ["## Plant variations", "",
            "Overshoot [kPa] up / down of the final calibration on plants that differ from the one it was tuned on "
            "(~ marks a step still oscillating at the end).", "", table(["plant"] + speeds, rows), ""]


def _study_sections(outcome):
    """Markdown sections of the studies that ran."""
    s, out = outcome.studies, []
    speeds = [f"{r.N_rpm:.0f}" for r in outcome.speeds]
    if "lambda" in s:
        out += _lambda_section(outcome, s["lambda"], speeds)
    if "limit" in s:
        out += _limit_section(outcome, s["limit"])
    if "i_band" in s:
        out += _band_section(outcome, s["i_band"])
    if "ff_error" in s:
        out += _ff_section(outcome, s["ff_error"], speeds)
    if "adaptation" in s:
        out += adaptation_section(outcome, s["adaptation"], speeds)
    if "speed_band" in s:
        out += _speed_band_section(outcome, s["speed_band"])
    if "schedule" in s:
        out += _schedule_section(outcome, s["schedule"], speeds)
    if "standing" in s:
        out += s["standing"].markdown()
    if len(outcome.final.select(plant=verify.NOMINAL)) < len(outcome.final):
        out += _variation_section(outcome, speeds)
    return out


def write_report(outcome, directory, calibration_path):
    """Write report.md, results.json and PNGs into ``directory``; the report path."""
    directory = output_dir(directory)
    lines = ["# Boost controller tune", "",
             f"Calibration: `{Path(calibration_path).name}`; {outcome.settings.summary()}.", "",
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
        plot_steps(r, directory / name)
        lines += [f"### {r.N_rpm:.0f} rpm", "", f"Active region {r.active_pct[0]:.1f}–{r.active_pct[1]:.1f} % duty.",
                  *[f"- rejected: {reason}" for reason in r.rejected], "", f"![{r.N_rpm:.0f} rpm]({name})", ""]
    plot_closed_loop(outcome.traces, directory / "closed_loop.png")
    path = directory / "report.md"
    write_text(path, "\n".join(lines) + "\n")
    write_json(results_dict(outcome), directory / "results.json", indent=None)
    return path


def results_dict(outcome):
    """JSON-ready summary of the tune."""
    speeds = []
    for r, g in zip(outcome.speeds, outcome.gains()):
        v = {d: outcome.nominal.at(r.N_rpm, d).to_dict() for d in verify.DIRECTIONS}
        speeds.append({"N_rpm": r.N_rpm, "model": r.model, "gains": vars(g), "verification": v,
                       "r0_kPa": r.r0_kPa, "r1_kPa": r.r1_kPa, "active_pct": list(r.active_pct),
                       "identified": [i.to_dict() for i in r.identified], "rejected": r.rejected})
    studies = {name: study.to_dict() for name, study in outcome.studies.items()}
    band = None if outcome.i_band_kPa is None else pipeline.band_entry(outcome.i_band_kPa)
    return {"lambda_s": outcome.lam_s, "schedule": outcome.schedule, "i_band_kPa": band,
            "feedforward_adaptation": outcome.adaptation, "speeds": speeds,
            "skipped": [{"N_rpm": N, "reason": reason} for N, reason in outcome.skipped], "studies": studies,
            "final": outcome.final.to_table(), "timings_s": outcome.timings_s}
