"""Feedforward adaptation on the simulated engine: three maps, 20 % apart, learn to the same feedforward."""

import numpy as np
import pytest

from ecuboost.controller import zero_table
from ecuboost.plant import load_plant_parameters
from ecuboost.sim import load_scenario, simulate_scenario

from calibrations import controller_calibration

HOLD_S, HOLDS = 6.0, 20
POINTS_KPA = (150.0, 170.0)


def steps_scenario(path):
    """Write and load a closed-loop scenario: HOLDS reference holds alternating 150 / 170 kPa at 3500 rpm, full throttle."""
    lines = [f"duration = {HOLD_S * HOLDS}", "sample_rate = 50.0", 'mode = "closed_loop"',
             "[[segment]]", "t = 0.0", "N = 3500.0", "throttle = 100.0", f"p_ref = {POINTS_KPA[0]}"]
    for k in range(1, HOLDS):
        lines += ["[[segment]]", f"t = {HOLD_S * k}", f"p_ref = {POINTS_KPA[k % 2]}"]
    path.write_text("\n".join(lines) + "\n")
    return load_scenario(path)


def hold_means(columns, hold):
    """Mean u_ff and I (%) over the last second of reference hold number ``hold``."""
    t = columns["t"]
    last = (t > HOLD_S * (hold + 1) - 1.0) & (t < HOLD_S * (hold + 1))
    return np.mean(columns["u_ff"][last]), np.mean(columns["I"][last])


def test_maps_off_by_minus_and_plus_20_percent_learn_the_same_feedforward(tmp_path):
    scenario = steps_scenario(tmp_path / "steps.toml")
    base = controller_calibration().updated(
        {"feedforward_adaptation": {"enabled": True, "rate_per_s": 0.5, "band_kPa": 3.0, "limit_pct": 25.0}})
    runs = {}
    for scale in (0.8, 1.0, 1.2):
        cal = base.updated({"feedforward": {"duty": (np.array(base.ff_duty) * scale).clip(0.0, 100.0).tolist()}})
        learned = zero_table(cal)
        columns = simulate_scenario(scenario, load_plant_parameters(), cal, learned)
        runs[scale] = (columns, learned, cal)
    for j, p_ref in enumerate(POINTS_KPA):
        last = HOLDS - 2 + j                       # the last hold at this reference
        at_map = [np.interp(p_ref, cal.ff_p_ref, cal.ff_duty[cal.ff_N.index(3500.0)]) for _, _, cal in runs.values()]
        final = [hold_means(columns, last) for columns, _, _ in runs.values()]
        u_ff = [u for u, _ in final]
        assert max(at_map) - min(at_map) > 15.0                      # the maps disagree by 15-21 % duty ...
        assert max(u_ff) - min(u_ff) < 1.0, (p_ref, u_ff)             # ... the learned feedforwards by < 1 %
        assert all(abs(i) < 1.0 for _, i in final), (p_ref, final)   # and the integral is back near zero
    for _, learned, cal in runs.values():
        assert np.abs(learned).max() <= cal.adapt_limit_pct
        assert np.count_nonzero(learned) == np.count_nonzero(learned[cal.ff_N.index(3500.0)])   # one speed visited
