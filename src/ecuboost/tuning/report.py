"""The tune report: a markdown file with tables and matplotlib PNGs (step and model per speed, closed-loop steps)."""

from pathlib import Path

import numpy as np

from ecuboost.atomicfile import output_dir, write_text
from ecuboost.jsonfile import write_json
from ecuboost.tuning import feedforward, limit as limit_mod, pipeline, rules, studies as plans, verify
from ecuboost.tuning.plots import plot_closed_loop, plot_steps
from ecuboost.tuning.verify import NOMINAL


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
        cells.append(_fmt(getattr(row, key)) + (" ~" if mark_oscillation and row.oscillating else ""))
    return " / ".join(cells)


def _verification_table(outcome):
    """Rows of the final verification per speed and step direction: overshoot, rise, settling, error, oscillation."""
    rows = []
    for r in outcome.speeds:
        for direction in verify.DIRECTIONS:
            v = outcome.nominal.at(r.N_rpm, direction)
            step = f"{v.r0_kPa:g} → {v.r1_kPa:g}"
            rows.append([f"{r.N_rpm:.0f}", step, v.overshoot_kPa, v.rise_s, v.settling_s,
                         v.steady_error_kPa, "yes" if v.oscillating else "no",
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


def _schedule_name(c):
    """Short name of schedule candidate ``c``: e2 and whether it is symmetric or up-only."""
    return f"e2 = {c['e2']:g}, {'symmetric' if c.get('kp_beta_neg', c['kp_beta']) == c['kp_beta'] else 'up only'}"


def _schedule_section(outcome, sc, speeds):
    """Markdown of the Kp-schedule study: effects, rise ratios to the physical limit, overshoot and rise per speed."""
    effect_rows = [[c["e1"], c["e2"], c["kp_beta"], c.get("kp_beta_neg", c["kp_beta"]), 100 * e["up_rise_gain"],
                    None if e["rise_gain"] is None else 100 * e["rise_gain"], e["overshoot_cost_kPa"],
                    e["excess_change_kPa"], e["oscillating"], e["unsettled"]]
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
           "feedforward adaptation), against that calibration without the schedule. Admissible: the mean rise "
           "time of the nominal up steps shorter, the worst overshoot over all plants no larger, the overshoot "
           "beyond the target (sum over speeds, directions and plants) no larger, no step oscillating or "
           "unsettled that was not without the schedule. Adopted among those: the largest up-step rise-time gain: "
           f"**{adopted}**. A candidate the nominal plant already rules out (no up-step gain, more overshoot or a "
           "new unsettled step there) does not run on the variations: its cost and unsettled steps are the nominal "
           "plant's, – marks the columns over all plants.", "",
           _table(["e1 [kPa]", "e2 [kPa]", "kp_beta", "kp_beta_neg", "up-step rise gain [%]",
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
                _table(["schedule"] + speeds, [[name] + row for name, row in zip(names, ratio_rows)]), ""]
    return out + ["Overshoot [kPa] and rise time [s], up / down, nominal plant (~ still oscillating at the end):",
                  "", _table(header, rows), ""]


def _limit_section(outcome, study):
    """Markdown of the physical limit of the up steps and the final calibration's rise time as a ratio to it."""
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
            _table(["N [rpm]", "p_ref step [kPa]", "time at u_hi [s]", "then FF duty [%]", "limit rise 10–90 % [s]",
                    "limit overshoot [kPa]", "final calibration rise [s]", "ratio to the limit"], rows), ""]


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


def _error_grid(rows, errors, speeds_rpm, cell):
    """Table rows, one per FF error, one column per speed, of ``cell(rows, N, error)``."""
    return [[f"{100 * e:+.0f} %"] + [cell(rows, N, e) for N in speeds_rpm] for e in errors]


def _ff_section(outcome, study, speeds):
    """Markdown of the feedforward-error study (first up steps): overshoot and settling tables, degradation limits."""
    rows, errors = study.all_rows(), sorted(study.candidates)
    speeds_rpm = [r.N_rpm for r in outcome.speeds]
    exact = rows.select(ff_error=0.0, repetition=1, direction="up")

    def metric(key):
        """Cell function: metric ``key`` of the first up step."""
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
            "Overshoot [kPa]:", "", _table(["FF step error"] + speeds, _error_grid(rows, errors, speeds_rpm,
                                                                                  metric("overshoot_kPa"))), "",
            "Settling time ±5 % [s]:", "", _table(["FF step error"] + speeds, _error_grid(rows, errors, speeds_rpm,
                                                                                        metric("settling_s"))), "",
            f"Where the response degrades (overshoot more than {rules.DEGRADED_OVERSHOOT_KPA:g} kPa above the "
            f"nominal one, or settling more than {rules.DEGRADED_SETTLING:g} times slower), as a fraction of the "
            "feedforward step and in duty (the thesis saw 7–8 % duty, ≈ 25 % of the step):", "",
            _table(["N [rpm]", "FF duty step [%]", "degrades below", "degrades above"], limit_rows), ""]


def _adaptation_name(a):
    """Short name of a [feedforward_adaptation] table ``a`` ("off" for None or enabled = false)."""
    if not (a or {}).get("enabled"):
        return "off"
    return f"rate {a['rate_per_s']:g}/s, band {a['band_kPa']:g} kPa, limit {a['limit_pct']:g} %"


def _candidate_name(c):
    """Short name of adaptation-study candidate ``c``: the adaptation and the integrator band."""
    adaptation = "no adaptation" if c["feedforward_adaptation"] is None else _adaptation_name(c["feedforward_adaptation"])
    return f"{adaptation}; integrator band {plans.band_text(c['i_band_kPa'])}"


def _adaptation_section(outcome, study, speeds):
    """Markdown of the feedforward-adaptation study: effects, per-repetition and last-repetition tables, the target."""
    off, reps = study.baseline, plans.REPETITIONS
    errors = sorted({row.ff_error for row in off})
    target = plans.TARGET_FF_ERRORS
    target_text = " and ".join(f"{100 * e:+.0f} %" for e in target)
    speeds_rpm = [r.N_rpm for r in outcome.speeds]
    effect_rows = [[_candidate_name(c), "not run" if e["met"] is None else f"{e['met']} / {e['steps']} ({e['met_off']})",
                    "not run" if e["met_all"] is None else f"{e['met_all']} / {e['steps_all']} ({e['met_all_off']})",
                    e["worst_kPa"], e["worst_off_kPa"], e["iae_kPa_s"], e["iae_off_kPa_s"], e["oscillating"],
                    e["exact_degraded"]]
                   for c, e in zip(study.candidates, study.effects)]
    shown = study.adopted if study.adopted is not None else rules.shown_adaptation(study.effects)
    on = study.rows[shown]
    adopted = "none (adaptation off)" if study.chosen is None else _candidate_name(study.chosen)
    with_text = _candidate_name(study.candidates[shown])
    if study.adopted is not None and outcome.adapted is not None:
        off, on = outcome.adapted
        with_text = (f"the final calibration ({_adaptation_name(outcome.adaptation)}; integrator band "
                     f"{plans.band_text(outcome.i_band_kPa)})")

    def pair(rows_of, N, e, key="overshoot_kPa", rep=reps):
        """'up / down' cell of ``key`` at repetition ``rep`` (~ still oscillating)."""
        return " / ".join(_fmt(getattr(rows_of.at(N, d, repetition=rep, ff_error=e), key)) +
                          (" ~" if rows_of.at(N, d, repetition=rep, ff_error=e).oscillating else "")
                          for d in verify.DIRECTIONS)

    per_rep = []
    for rep in range(1, reps + 1):
        row = [rep]
        for rows_of in (off, on):
            chosen = [r for r in rows_of.select(repetition=rep) if r.ff_error in target]
            row += [rules.worst(chosen), max(r.settling_s / rules.exact_row(rows_of, r, rep).settling_s
                                             for r in chosen), sum(r.iae_kPa_s for r in chosen)]
        per_rep.append(row)
    goal = []
    for r in outcome.speeds:
        for e in target:
            for d in verify.DIRECTIONS:
                row = on.at(r.N_rpm, d, repetition=reps, ff_error=e)
                met = rules.adapted_ok(row, rules.exact_row(on, row, reps))
                goal.append([f"{r.N_rpm:.0f}", f"{100 * e:+.0f} %", d, row.overshoot_kPa,
                             "yes" if row.oscillating else "no", row.settling_s,
                             rules.exact_row(on, row, reps).settling_s, rules.exact_row(off, row, reps).settling_s,
                             ("yes" if met else "**no**") + ("" if rules.reachable(off, row) else
                                                             " (exact FF without adaptation misses it too)")])
    return ["## Feedforward adaptation", "",
            "`[feedforward_adaptation]`: the tick moves a share of the integral into a learned correction of the "
            f"feedforward map while on target. Cases: every FF error above at every speed, {reps} repetitions of "
            "the up and the down reference step in one run, so the adaptation learns across them. Each adaptation "
            "candidate runs with the adopted integrator band and with the next wider admissible one: a feedforward "
            "step too large leaves, with the P term alone, a steady error that a band narrower than it never "
            "integrates away, and then the adaptation never learns. Target after the last repetition: overshoot ≤ "
            f"{rules.ADAPTED_OVERSHOOT_KPA:g} kPa, not oscillating, settling within {rules.ADAPTED_SETTLING:g}× "
            "the settling time of the same step with the exact feedforward and the same controller. Judged on the "
            "steps whose exact-feedforward response without adaptation meets the target itself (the others no "
            "feedforward adaptation can fix; marked below). Admissible: more steps meeting the target (all "
            "errors) than without adaptation, none newly oscillating, no exact-feedforward step degraded against "
            "the calibration without adaptation (overshoot more than "
            f"{rules.DEGRADED_OVERSHOOT_KPA:g} kPa or settling more than {rules.DEGRADED_SETTLING:g}× worse) at "
            f"any repetition. Adopted among those: the most steps meeting the target at {target_text}, then at all "
            f"errors, then the least worst overshoot there, then the least IAE: **{adopted}**. Every candidate runs "
            f"with the exact feedforward; {target_text} only for those that degrade none of its steps, the other "
            "errors only for the candidates that could still be adopted (with the most steps met at "
            f"{target_text} so far): “not run” and – mark what was not needed.", "",
            _table(["candidate", f"target met at {target_text} (without)", "target met, all errors (without)",
                    f"worst overshoot at {target_text} [kPa]", "without [kPa]", "IAE, all errors [kPa s]",
                    "without [kPa s]", "new oscillating", "exact FF degraded"], effect_rows), "",
            f"Per repetition at {target_text}, over speeds and directions, without adaptation and with "
            f"{with_text}: worst overshoot, worst settling time over the same "
            "controller's exact-feedforward one, total IAE:", "",
            _table(["repetition", "without: worst overshoot [kPa]", "settling ratio", "IAE [kPa s]",
                    "with: worst overshoot [kPa]", "settling ratio", "IAE [kPa s]"], per_rep), "",
            f"Overshoot [kPa] up / down at repetition {reps}, without adaptation (~ still oscillating):", "",
            _table(["FF step error"] + speeds, _error_grid(off, errors, speeds_rpm, pair)), "",
            "With adaptation:", "", _table(["FF step error"] + speeds, _error_grid(on, errors, speeds_rpm, pair)), "",
            f"Settling time ±5 % [s] up / down at repetition {reps}, with adaptation:", "",
            _table(["FF step error"] + speeds, _error_grid(on, errors, speeds_rpm,
                                                           lambda rows_of, N, e: pair(rows_of, N, e, "settling_s"))),
            "", f"The target at repetition {reps}, with adaptation:", "",
            _table(["N [rpm]", "FF step error", "step", "overshoot [kPa]", "oscillating", "settling [s]",
                    "exact FF settling, same controller [s]", "exact FF settling, no adaptation [s]", "met"], goal),
            ""]


def _speed_band_section(outcome, study):
    """Markdown of the per-speed integrator band: each narrower band's effect at the speeds that missed the target."""
    rows = []
    for k, (c, effect) in enumerate(zip(study.candidates, study.effects)):
        for N, e in (effect or {}).items():
            rows.append([f"{N:.0f}", plans.band_text(c["i_band_kPa"]), f"{e['met']} / {e['steps']}", e["worst_kPa"],
                         "yes" if e["reachable"] else "no", e["exact_degraded"],
                         "**adopted**" if study.adopted.get(N) == k else ""])
    return ["## Integrator band per speed", "",
            "Where the adopted adaptation still misses its target at a speed (any step at "
            f"{' and '.join(f'{100 * e:+.0f} %' for e in plans.TARGET_FF_ERRORS)} or with the exact feedforward "
            f"after repetition {plans.REPETITIONS}, an exact-feedforward step that misses it without adaptation, "
            "or one the adaptation degrades), each narrower band runs there, with the adaptation and without it. "
            "Where a speed's boost range is only a few kPa the reference step is smaller than the band: the "
            "band never holds the integral, which collects the area of the rise while the wastegate is already "
            "shut, and the adaptation learns that transient. Adopted per speed: the widest band meeting the "
            "target there (the wider the band, the larger a feedforward error the integral and the adaptation "
            f"still correct); `[pid] i_band_kPa` becomes a table over N: **{plans.band_text(outcome.i_band_kPa)}**.",
            "", _table(["N [rpm]", "band", "steps meeting the target", "worst overshoot [kPa]",
                        "exact FF meets it without adaptation", "exact FF degraded", ""], rows), ""]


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
    if "limit" in s:
        out += _limit_section(outcome, s["limit"])
    if "i_band" in s:
        out += _band_section(outcome, s["i_band"])
    if "ff_error" in s:
        out += _ff_section(outcome, s["ff_error"], speeds)
    if "adaptation" in s:
        out += _adaptation_section(outcome, s["adaptation"], speeds)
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
    """Write report.md, results.json and the PNGs of ``outcome`` into ``directory``; return the report path."""
    directory = output_dir(directory)
    lines = ["# Boost controller tune", "",
             f"Calibration: `{Path(calibration_path).name}`; λ = {outcome.lam_s:g} s; Kp schedule "
             f"e1 = {outcome.schedule['e1']:g} kPa, e2 = {outcome.schedule['e2']:g} kPa, "
             f"kp_beta = {outcome.schedule['kp_beta']:g}, "
             f"kp_beta_neg = {outcome.schedule.get('kp_beta_neg', outcome.schedule['kp_beta']):g}; integrator band "
             f"{plans.band_text(outcome.i_band_kPa)}; feedforward "
             f"adaptation {_adaptation_name(outcome.adaptation)}.", "",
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
    """JSON-ready summary: per speed model, gains, identifications and verification; the studies; timings."""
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
