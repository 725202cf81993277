"""The printed metrics table: units on values, a reason where a metric is missing."""

import numpy as np

from ecuboost.hil.metrics import metrics_table, step_response_metrics


def test_values_carry_units_and_missing_settling_says_why():
    lines = metrics_table({"overshoot_kPa": 4.03, "settling_time_s": None, "deadline_misses": 0}).splitlines()
    rows = {line.split()[0]: line.split(None, 1)[1] for line in lines}
    assert rows["overshoot_kPa"] == "4.03 kPa"
    assert rows["settling_time_s"] == "n/a (a step did not settle in its band)"
    assert rows["deadline_misses"].startswith("0")
    assert rows["rise_time_s"] == "n/a"


def test_a_run_that_ends_at_a_reference_step_reports_the_steps_before_it():
    t = np.arange(0.0, 4.0, 0.01)
    p_ref = np.where(t < 1.0, 150.0, 170.0)
    p_ref[-1] = 180.0                      # the run was interrupted at the instant of the next step
    p_ic = np.where(t < 1.0, 150.0, 170.0 - 20.0 * np.exp(-(t - 1.0) / 0.1))
    metrics = step_response_metrics(t, p_ref, p_ic)
    assert [(s["from_kPa"], s["to_kPa"]) for s in metrics["steps"]] == [(150.0, 170.0)]
    assert metrics["overshoot_kPa"] == 0.0 and metrics["rise_time_s"] is not None
