"""The standing-error study: reachable levels with the whole feedforward map off by ±20 %, repeated.

:class:`LevelCase`: the reference alternates between two levels (standing error: mean |e| over TAIL_S);
:class:`PullCase`: it holds while the speed ramps (largest |e| once reached).
"""

from dataclasses import asdict, dataclass

import numpy as np

from ecuboost.calibration import Calibration
from ecuboost.plant.conditions import Conditions

HOLD_S = 4.0
"""Time at each reference level (s)."""
TAIL_S = 1.0
"""Last part of each level over which the standing error is the mean |e| (s)."""
SETTLE_KPA = 2.0
"""Settling band around the reference (kPa)."""
SETTLE_HOLD_S = 0.5
"""Time inside the settling band a level must end with (s)."""
WARMUP_S = 15.0
"""Closed-loop time at the first level from a plant at rest, not recorded (s)."""
RATE_HZ = 100.0
"""Sample rate of the recorded signals (Hz)."""
THROTTLE_PCT = 100.0
"""Throttle of every case (%)."""
MAP_SCALES = (0.8, 0.9, 1.0, 1.1, 1.2)
"""Factors on the whole feedforward map (duties clipped to u_lo..u_hi)."""
REPETITIONS = 5
"""Up/down pairs per level case, and pulls per pull case; the adaptation learns across them."""
PULL_KPA = 170.0
"""Reference of the pull (kPa)."""
PULL_FROM_RPM, PULL_TO_RPM, PULL_S = 2500.0, 5500.0, 10.0
"""The pull's speed ramp: from, to (rpm) and its duration (s)."""
MARGIN_FRACTION = 0.15
"""Share of a speed's boost range kept free below its lowest and above its highest level."""


@dataclass(frozen=True)
class LevelCase:
    """Closed loop at N_rpm between levels (kPa), map scaled; ``cal`` a file-layout dict."""

    N_rpm: float
    levels_kPa: tuple
    cal: dict
    map_scale: float = 1.0
    adaptation: bool = True
    repetitions: int = REPETITIONS
    plant_file: str = None

    @property
    def sequence_kPa(self):
        """Reference of each level (kPa)."""
        return [self.levels_kPa[k % 2] for k in range(2 * self.repetitions + 1)]


@dataclass(frozen=True)
class PullCase:
    """``p_ref_kPa`` held while the speed ramps, map scaled."""

    cal: dict
    map_scale: float = 1.0
    adaptation: bool = True
    p_ref_kPa: float = PULL_KPA
    repetitions: int = REPETITIONS
    plant_file: str = None


def scaled_map(cal: dict, scale, adaptation) -> Calibration:
    """Calibration with feedforward duties times ``scale``; adaptation off keeps its hold bands (for ki_after_s)."""
    lo, hi = cal["pid"]["u_lo"], cal["pid"]["u_hi"]
    ff = cal["feedforward"]
    duty = np.clip(np.asarray(ff["duty"], dtype=np.float64) * scale, lo, hi).tolist()
    doc = {**cal, "feedforward": {**ff, "duty": duty}}
    if "feedforward_adaptation" in doc:
        doc["feedforward_adaptation"] = {**doc["feedforward_adaptation"], "enabled": bool(adaptation)}
    return Calibration.from_dict(doc, "standing-error case")


def _closed_loop(case, cal, schedule, duration_s, learned=None):
    """Recorded columns of ``schedule`` over ``duration_s`` (s) after the warm-up."""
    from ecuboost.sim.simulate import simulate_closed_loop
    from ecuboost.tuning.verify import plant_parameters

    return simulate_closed_loop(plant_parameters(case.plant_file), cal, schedule, duration_s, sample_rate_Hz=RATE_HZ,
                                conditions=Conditions(warmup_s=WARMUP_S), learned=learned)


def level_metrics(t_s, y_kPa, r0_kPa, r1_kPa) -> dict:
    """Overshoot, standing error (kPa), settling, rise (s), oscillation of a level r0 → r1 (kPa)."""
    e = y_kPa - r1_kPa
    sign = 1.0 if r1_kPa >= r0_kPa else -1.0
    tail = t_s >= t_s[-1] - TAIL_S
    outside = np.flatnonzero(np.abs(e) > SETTLE_KPA)
    settling = 0.0 if not outside.size else float(t_s[min(outside[-1] + 1, len(t_s) - 1)])
    if settling > t_s[-1] - SETTLE_HOLD_S:
        settling = float("nan")
    last = t_s >= t_s[-1] - 2.0 * TAIL_S
    crossings = int(np.count_nonzero(np.diff(np.sign(e[last])) != 0))
    progress = (y_kPa - r0_kPa) / (r1_kPa - r0_kPa)
    hit10, hit90 = (np.flatnonzero(progress >= level) for level in (0.1, 0.9))
    rise = float(t_s[hit90[0]] - t_s[hit10[0]]) if hit10.size and hit90.size else float("nan")
    return {"overshoot_kPa": max(float(np.max(sign * e)), 0.0),
            "standing_kPa": float(np.mean(np.abs(e[tail]))),
            "settling_s": settling,
            "oscillating": bool(np.ptp(y_kPa[last]) > SETTLE_KPA and crossings >= 2),
            "rise_s": rise}


@dataclass(frozen=True)
class LevelRow:
    """One held level: where it ran and its metrics (kPa, s); ``rise_ratio`` over the physical limit for up steps."""

    N_rpm: float
    r0_kPa: float
    r1_kPa: float
    map_scale: float
    adaptation: bool
    direction: str
    start: str
    repetition: int
    overshoot_kPa: float
    standing_kPa: float
    settling_s: float
    oscillating: bool
    rise_s: float
    rise_ratio: float = None

    def to_dict(self) -> dict:
        """Plain dict; ``rise_ratio`` only where set."""
        row = asdict(self)
        return row if self.rise_ratio is not None else {k: v for k, v in row.items() if k != "rise_ratio"}


@dataclass(frozen=True)
class PullRow:
    """One pull: largest |e| after reaching the reference (kPa, NaN if never) and the speed there (rpm)."""

    p_ref_kPa: float
    map_scale: float
    adaptation: bool
    repetition: int
    pull_abs_e_kPa: float
    reached_rpm: float


def run_level_case(case: LevelCase) -> list:
    """A LevelRow per level."""
    from ecuboost.sim.schedule import Schedule

    levels = case.sequence_kPa
    knots = np.arange(len(levels)) * HOLD_S
    inputs = np.array([[case.N_rpm, THROTTLE_PCT, np.nan, r] for r in levels], dtype=np.float64)
    cal = scaled_map(case.cal, case.map_scale, case.adaptation)
    run = _closed_loop(case, cal, Schedule(knots, inputs, np.zeros(len(levels))), len(levels) * HOLD_S)
    t, y = run["t"], run["p_ic"]
    per_level = round(HOLD_S * RATE_HZ)
    rows = []
    for k in range(1, len(levels)):
        part = slice(k * per_level, (k + 1) * per_level)
        rows.append(LevelRow(N_rpm=case.N_rpm, r0_kPa=levels[k - 1], r1_kPa=levels[k], map_scale=case.map_scale,
                             adaptation=case.adaptation, direction="up" if levels[k] > levels[k - 1] else "down",
                             start="low" if case.levels_kPa[0] < case.levels_kPa[1] else "high",
                             repetition=(k + 1) // 2,
                             **level_metrics(t[part] - t[part][0], y[part], levels[k - 1], levels[k])))
    return rows


def run_pull_case(case: PullCase) -> list:
    """A PullRow per pull, the learned table carried over."""
    from ecuboost.sim.schedule import Schedule

    cal = scaled_map(case.cal, case.map_scale, case.adaptation)
    learned = np.zeros((len(cal.ff_N), len(cal.ff_p_ref)))
    inputs = np.array([[PULL_FROM_RPM, THROTTLE_PCT, np.nan, case.p_ref_kPa],
                       [PULL_TO_RPM, THROTTLE_PCT, np.nan, case.p_ref_kPa]], dtype=np.float64)
    schedule = Schedule(np.array([0.0, PULL_S]), inputs, np.array([0.0, 1.0]))
    rows = []
    for k in range(case.repetitions):
        run = _closed_loop(case, cal, schedule, PULL_S, learned if cal.adapt_enabled else None)
        e = run["p_ic"] - case.p_ref_kPa
        reached = np.flatnonzero(e >= 0.0)
        worst = float(np.max(np.abs(e[reached[0]:]))) if reached.size else float("nan")
        rows.append(PullRow(p_ref_kPa=case.p_ref_kPa, map_scale=case.map_scale, adaptation=case.adaptation,
                            repetition=k + 1, pull_abs_e_kPa=worst,
                            reached_rpm=float(run["N"][reached[0]]) if reached.size else float("nan")))
    return rows


def level_pairs(result, step_kPa=30.0) -> list:
    """(low, high kPa) pairs at one speed: the verification pair and one near each end where room allows."""
    boost = np.maximum.accumulate(np.asarray(result.boost_kPa, dtype=np.float64))
    p_lo, p_hi = float(boost[0]), float(boost[-1])
    margin = MARGIN_FRACTION * (p_hi - p_lo)
    step = result.r1_kPa - result.r0_kPa
    pairs = {(result.r0_kPa, result.r1_kPa)}
    if p_hi - p_lo - 2.0 * margin >= step + 10.0:
        low = round(p_lo + margin, 1)
        high = round(p_hi - margin, 1)
        pairs |= {(low, round(low + step, 1)), (round(high - step, 1), high)}
    return sorted(pairs)


def level_cases(speeds, cal, scales=MAP_SCALES, adaptation=(False, True), plant_file=None) -> list:
    """LevelCases: speed × pair × start × map scale × adaptation."""
    return [LevelCase(r.N_rpm, pair if start == "low" else pair[::-1], cal, scale, adapt, plant_file=plant_file)
            for r in speeds for pair in level_pairs(r) for start in ("low", "high") for scale in scales
            for adapt in adaptation]


def pull_cases(cal, scales=MAP_SCALES, adaptation=(False, True), plant_file=None) -> list:
    """The pull at every map scale, adaptation off and on."""
    return [PullCase(cal, scale, adapt, plant_file=plant_file) for scale in scales for adapt in adaptation]
