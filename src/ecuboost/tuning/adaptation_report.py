"""The tune report's feedforward-adaptation section."""

from ecuboost.tuning import rules, ruletext, studies as plans, verify
from ecuboost.tuning.markdown import error_grid, fmt, table


def candidate_name(c) -> str:
    """Short name of an adaptation candidate: adaptation and band (kPa)."""
    adaptation = ("no adaptation" if c["feedforward_adaptation"] is None
                  else plans.adaptation_text(c["feedforward_adaptation"]))
    return f"{adaptation}; integrator band {plans.band_text(c['i_band_kPa'])}"


def _effect_rows(study) -> list:
    """Rows per candidate: steps meeting the target, overshoot, IAE, the rest."""
    return [[candidate_name(c), "not run" if e.met is None else f"{e.met} / {e.steps} ({e.met_off})",
             "not run" if e.met_all is None else f"{e.met_all} / {e.steps_all} ({e.met_all_off})",
             e.worst_kPa, e.worst_off_kPa, e.iae_kPa_s, e.iae_off_kPa_s, e.oscillating,
             e.exact_degraded]
            for c, e in zip(study.candidates, study.effects)]


def _compared(outcome, study) -> tuple:
    """(rows without, rows with, name of "with"): the final calibration's if adopted, else the shown candidate's."""
    shown = study.adopted if study.adopted is not None else rules.shown_adaptation(study.effects)
    if study.adopted is not None and outcome.adapted is not None:
        off, on = outcome.adapted
        return off, on, (f"the final calibration ({plans.adaptation_text(outcome.adaptation)}; integrator band "
                         f"{plans.band_text(outcome.i_band_kPa)})")
    return study.baseline, study.rows[shown], candidate_name(study.candidates[shown])


def _per_repetition(off, on) -> list:
    """Rows per repetition at the target errors: worst overshoot (kPa), settling ratio, IAE (kPa s)."""
    target, out = plans.TARGET_FF_ERRORS, []
    for rep in range(1, plans.REPETITIONS + 1):
        row = [rep]
        for rows_of in (off, on):
            chosen = [r for r in rows_of.select(repetition=rep) if r.ff_error in target]
            row += [rules.worst(chosen), max(r.settling_s / rules.exact_row(rows_of, r, rep).settling_s
                                             for r in chosen), sum(r.iae_kPa_s for r in chosen)]
        out.append(row)
    return out


def _target_rows(speeds, off, on) -> list:
    """Rows per speed, target error and direction at the last repetition."""
    reps, out = plans.REPETITIONS, []
    for r in speeds:
        for e in plans.TARGET_FF_ERRORS:
            for d in verify.DIRECTIONS:
                row = on.at(r.N_rpm, d, repetition=reps, ff_error=e)
                met = rules.adapted_ok(row, rules.exact_row(on, row, reps))
                out.append([f"{r.N_rpm:.0f}", f"{100 * e:+.0f} %", d, row.overshoot_kPa,
                            "yes" if row.oscillating else "no", row.settling_s,
                            rules.exact_row(on, row, reps).settling_s, rules.exact_row(off, row, reps).settling_s,
                            ("yes" if met else "**no**") + ("" if rules.reachable(off, row) else
                                                            " (exact FF without adaptation misses it too)")])
    return out


def _pair(rows_of, N, e, key="overshoot_kPa"):
    """'up / down' cell of ``key`` at ``N`` (rpm), FF error ``e``, last repetition (~: oscillating)."""
    cells = (rows_of.at(N, d, repetition=plans.REPETITIONS, ff_error=e) for d in verify.DIRECTIONS)
    return " / ".join(fmt(getattr(row, key)) + (" ~" if row.oscillating else "") for row in cells)


def _settling_pair(rows_of, N, e):
    """:func:`_pair` of the settling time (s)."""
    return _pair(rows_of, N, e, "settling_s")


def _intro(adopted) -> str:
    """The section's opening paragraph."""
    target_text = ruletext.target_errors_text()
    return ("`[feedforward_adaptation]`: the tick moves a share of the integral into a learned correction of the "
            f"feedforward map while on target. Cases: every FF error above at every speed, {plans.REPETITIONS} "
            "repetitions of the up and the down reference step in one run, so the adaptation learns across them. "
            "Each adaptation candidate runs with the adopted integrator band and with the next wider admissible one: "
            "a feedforward step too large leaves, with the P term alone, a steady error that a band narrower than it "
            f"never integrates away, and then the adaptation never learns. {ruletext.ADAPTATION_TARGET}. Judged on "
            "the steps whose exact-feedforward response without adaptation meets the target itself (the others no "
            f"feedforward adaptation can fix; marked below). {ruletext.ADAPTATION}: **{adopted}**. Every candidate "
            f"runs with the exact feedforward; {target_text} only for those that degrade none of its steps, the other "
            "errors only for the candidates that could still be adopted (with the most steps met at "
            f"{target_text} so far): “not run” and – mark what was not needed.")


def adaptation_section(outcome, study, speeds) -> list:
    """Markdown lines of the adaptation study; ``speeds``: column heads (rpm)."""
    reps, target_text = plans.REPETITIONS, ruletext.target_errors_text()
    errors = sorted({row.ff_error for row in study.baseline})
    speeds_rpm = [r.N_rpm for r in outcome.speeds]
    off, on, with_text = _compared(outcome, study)
    adopted = "none (adaptation off)" if study.chosen is None else candidate_name(study.chosen)
    return ["## Feedforward adaptation", "", _intro(adopted), "",
            table(["candidate", f"target met at {target_text} (without)", "target met, all errors (without)",
                   f"worst overshoot at {target_text} [kPa]", "without [kPa]", "IAE, all errors [kPa s]",
                   "without [kPa s]", "new oscillating", "exact FF degraded"], _effect_rows(study)), "",
            f"Per repetition at {target_text}, over speeds and directions, without adaptation and with "
            f"{with_text}: worst overshoot, worst settling time over the same "
            "controller's exact-feedforward one, total IAE:", "",
            table(["repetition", "without: worst overshoot [kPa]", "settling ratio", "IAE [kPa s]",
                   "with: worst overshoot [kPa]", "settling ratio", "IAE [kPa s]"], _per_repetition(off, on)), "",
            f"Overshoot [kPa] up / down at repetition {reps}, without adaptation (~ still oscillating):", "",
            table(["FF step error"] + speeds, error_grid(off, errors, speeds_rpm, _pair)), "",
            "With adaptation:", "", table(["FF step error"] + speeds, error_grid(on, errors, speeds_rpm, _pair)), "",
            f"Settling time ±5 % [s] up / down at repetition {reps}, with adaptation:", "",
            table(["FF step error"] + speeds, error_grid(on, errors, speeds_rpm, _settling_pair)),
            "", f"The target at repetition {reps}, with adaptation:", "",
            table(["N [rpm]", "FF step error", "step", "overshoot [kPa]", "oscillating", "settling [s]",
                   "exact FF settling, same controller [s]", "exact FF settling, no adaptation [s]", "met"],
                  _target_rows(outcome.speeds, off, on)),
            ""]
