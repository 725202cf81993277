"""The printed metrics table: units on values, a reason where a metric is missing."""

from ecuboost.hil.metrics import metrics_table


def test_values_carry_units_and_missing_settling_says_why():
    lines = metrics_table({"overshoot_kPa": 4.03, "settling_time_s": None, "deadline_misses": 0}).splitlines()
    rows = {line.split()[0]: line.split(None, 1)[1] for line in lines}
    assert rows["overshoot_kPa"] == "4.03 kPa"
    assert rows["settling_time_s"] == "n/a (a step did not settle in its band)"
    assert rows["deadline_misses"].startswith("0")
    assert rows["rise_time_s"] == "n/a"
