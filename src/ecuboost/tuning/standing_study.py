"""The standing-error study: the tuned integrator band against [integral], judged by TARGETS.

[integral] integrates the error predicted ``lead_s`` = 2·T·ζ + θ (s) ahead; fewer misses wins.
"""

import math
from dataclasses import asdict, replace

import numpy as np

from ecuboost.tuning import standing
from ecuboost.tuning.limit import limit_case
from ecuboost.tuning.verify import Case

TARGETS = {"overshoot_kPa": 5.0, "standing_kPa": 0.5, "rise_ratio": 1.2, "pull_abs_e_kPa": 3.0}
"""After the last repetition: overshoot, standing error (kPa), up-step rise over the physical limit; pull |e| (kPa)."""
QUICK_SCALES = (0.8, 1.0, 1.2)
"""Map scales of the default study; ``exhaustive`` runs standing.MAP_SCALES."""
INTEGRAL = {"enabled": True, "ki_e1_kPa": 2.0, "ki_e2_kPa": 8.0, "ki_beta": 3.0, "ki_after_s": 1.0,
            "limit_rel": 0.4, "limit_pct": 5.0}
"""The [integral] candidate (lead_s added per speed): Ki tripled from 8 kPa of error once the reference has been
held 1 s (MED17-style), |I| <= 40 % of the feedforward + 5 %."""
ADAPTATION = {"settle_s": 1.0, "band_kPa": 5.0, "band_rpm": 100.0}
"""[feedforward_adaptation] keys of the [integral] candidate: learn 1 s after the reference moved (> 5 kPa) or the
speed (> 100 rpm: not on a pull), within 5 kPa of it."""
DEFAULT_ADAPTATION = {"enabled": True, "rate_per_s": 2.0, "limit_pct": 15.0, **ADAPTATION}
"""Adaptation of a tune without the adaptation study (what it adopts on the shipped engine)."""


def integral_section(speeds) -> dict:
    """[integral] table for ``speeds`` with lead_s = 2·T·ζ + θ (s)."""
    lead = [round(2.0 * r.model["T"] * r.model["zeta"] + r.model["delay_s"], 3) for r in speeds]
    return {**INTEGRAL, "lead_s": {"N": [float(r.N_rpm) for r in speeds], "value": lead}}


def physical_limits(speeds, cal, plant_file=None) -> dict:
    """{(N rpm, low, high): rise time s} of each up step at the physical limit."""
    return {(r.N_rpm, *pair): limit_case(Case(r.N_rpm, pair[0], pair[1], cal, plant_file=plant_file))[0].rise_s
            for r in speeds for pair in standing.level_pairs(r)}


def run(design, settings, runner, exhaustive=False) -> dict:
    """{"levels": [...], "pulls": [...]} of ``settings`` on ``runner``."""
    cal = design.calibration(settings)
    scales = standing.MAP_SCALES if exhaustive else QUICK_SCALES
    levels = runner.map(standing.run_level_case, standing.level_cases(design.speeds, cal, scales,
                                                                     plant_file=design.plant_file))
    pulls = runner.map(standing.run_pull_case, standing.pull_cases(cal, scales, plant_file=design.plant_file))
    limits = physical_limits(design.speeds, cal, design.plant_file)
    rows = [_with_ratio(row, limits) for part in levels for row in part]
    return {"levels": rows, "pulls": [row for part in pulls for row in part]}


def _with_ratio(row, limits):
    """``row`` with its rise ratio over ``limits`` (up steps)."""
    if row.direction != "up":
        return row
    limit = limits[(row.N_rpm, row.r0_kPa, row.r1_kPa)]
    return replace(row, rise_ratio=row.rise_s / limit if limit > 0 else math.nan)


def _missed(row) -> bool:
    """A level row missing a target."""
    return (not row.overshoot_kPa <= TARGETS["overshoot_kPa"] or not row.standing_kPa <= TARGETS["standing_kPa"]
            or row.oscillating or (row.direction == "up" and not row.rise_ratio <= TARGETS["rise_ratio"]))


def last(result, adaptation=None) -> list:
    """Level rows of the last repetition."""
    return [row for row in result["levels"] if row.repetition == standing.REPETITIONS
            and (adaptation is None or row.adaptation == adaptation)]


def misses(result) -> int:
    """Last-repetition level rows and pulls missing a target."""
    pulls = [row for row in result["pulls"] if row.repetition == standing.REPETITIONS
             and not math.isnan(row.pull_abs_e_kPa) and row.pull_abs_e_kPa > TARGETS["pull_abs_e_kPa"]]
    return sum(map(_missed, last(result))) + len(pulls)


def _worst(values):
    """Largest finite value, or NaN."""
    finite = [v for v in values if not math.isnan(v)]
    return max(finite) if finite else math.nan


def summary(result) -> list:
    """Per speed and adaptation after the last repetition: worst figures (kPa, s), misses / levels."""
    table = []
    for N in sorted({row.N_rpm for row in result["levels"]}):
        for adaptation in (False, True):
            rows = [row for row in last(result, adaptation) if row.N_rpm == N]
            settling = [row.settling_s for row in rows]
            table.append({"N_rpm": N, "adaptation": adaptation,
                          "overshoot_kPa": max(row.overshoot_kPa for row in rows),
                          "standing_kPa": max(row.standing_kPa for row in rows),
                          "settling_s": math.nan if any(map(math.isnan, settling)) else max(settling),
                          "oscillating": sum(row.oscillating for row in rows),
                          "rise_ratio": _worst([row.rise_ratio for row in rows if row.direction == "up"]),
                          "missed": sum(map(_missed, rows)), "levels": len(rows)})
    return table


def pull_summary(result) -> list:
    """Per map scale and adaptation: first and last pull's |e| (kPa)."""
    rows = result["pulls"]
    return [{"map_scale": scale, "adaptation": adaptation,
             **{f"pull{k}_abs_e_kPa": next(r.pull_abs_e_kPa for r in rows if r.map_scale == scale
                                           and r.adaptation == adaptation and r.repetition == k)
                for k in (1, standing.REPETITIONS)}}
            for scale in sorted({r.map_scale for r in rows}) for adaptation in (False, True)]


def choose(results) -> int:
    """Adopted candidate: fewest misses, then smallest standing error."""
    return min(range(len(results)), key=lambda i: (misses(results[i]),
                                                  float(np.max([r.standing_kPa for r in last(results[i])]))))


def _cell(value, digits=2):
    """Number as text (n/a for NaN)."""
    return "n/a" if isinstance(value, float) and math.isnan(value) else f"{value:.{digits}f}"


class StandingResult:
    """The study's candidates, results and adopted index."""

    def __init__(self, candidates, results):
        self.candidates, self.results = candidates, results
        self.adopted = choose(results)

    def to_dict(self) -> dict:
        """JSON-ready result."""
        return {"candidates": self.candidates, "adopted": self.adopted, "targets": TARGETS,
                "results": [{"summary": summary(r), "pulls": pull_summary(r), "misses": misses(r),
                             "levels": [{k: (v if isinstance(v, (bool, str)) else float(v))
                                         for k, v in row.to_dict().items()} for row in r["levels"]],
                             "pull_rows": [asdict(row) for row in r["pulls"]]} for r in self.results]}

    def markdown(self) -> list:
        """Report lines."""
        lines = ["## Standing-error study", "",
                 f"Every tuned speed × reachable level pairs (both starts) × whole-map scale × adaptation off/on, "
                 f"{standing.REPETITIONS} up/down repetitions of {standing.HOLD_S:g} s per level; the pull holds "
                 f"{standing.PULL_KPA:g} kPa from {standing.PULL_FROM_RPM:.0f} to {standing.PULL_TO_RPM:.0f} rpm in "
                 f"{standing.PULL_S:g} s. Targets after the last repetition: overshoot ≤ "
                 f"{TARGETS['overshoot_kPa']:g} kPa, standing error (mean |e|, last {standing.TAIL_S:g} s) ≤ "
                 f"{TARGETS['standing_kPa']:g} kPa, no oscillation, up-step rise ≤ {TARGETS['rise_ratio']:g}× the "
                 f"physical limit; pull |e| ≤ {TARGETS['pull_abs_e_kPa']:g} kPa once reached. Adopted: "
                 f"**{self.candidates[self.adopted]}**.", ""]
        for name, result in zip(self.candidates, self.results):
            rows = [[f"{s['N_rpm']:.0f}", "on" if s["adaptation"] else "off", _cell(s["overshoot_kPa"]),
                     _cell(s["standing_kPa"]), _cell(s["settling_s"]), str(s["oscillating"]), _cell(s["rise_ratio"]),
                     f"{s['missed']}/{s['levels']}"] for s in summary(result)]
            pulls = [[f"{p['map_scale']:g}", "on" if p["adaptation"] else "off",
                      _cell(p["pull1_abs_e_kPa"]), _cell(p[f"pull{standing.REPETITIONS}_abs_e_kPa"])]
                     for p in pull_summary(result)]
            lines += [f"### {name}: {misses(result)} cases miss a target", "",
                      "| N rpm | adaptation | worst overshoot kPa | worst standing kPa | worst settling s | "
                      "oscillating | worst rise ratio | missed |", "|---|---|---|---|---|---|---|---|",
                      *["| " + " | ".join(r) + " |" for r in rows], "",
                      "| map scale | adaptation | pull 1 max abs(e) kPa | last pull max abs(e) kPa |",
                      "|---|---|---|---|", *["| " + " | ".join(r) + " |" for r in pulls], ""]
        return lines
