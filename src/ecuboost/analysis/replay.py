"""The plant model run open loop on a record's own logged inputs (speed, throttle, duty, ambient conditions)."""

import numpy as np

from ecuboost.plant.conditions import Conditions
from ecuboost.sim.schedule import Schedule
from ecuboost.sim.simulate import simulate_open_loop


def plant_on_record(plant, data, outputs, duty_pct=None, ramped=True, parts=None):
    """{output: series over the record} of ``plant`` simulated on the logged N (rpm), throttle (%, 100 where not
    logged) and duty ``duty_pct`` (%, default the logged wg_dc) of the records ``parts`` of ``data`` (default all; NaN
    elsewhere), each from a warm-up on its first inputs at its median p_amb (kPa) and T_amb (K) (101.3 kPa, 298 K
    where not logged); the inputs linear between samples (``ramped``) or held from one to the next."""
    d = data
    duty_pct = d["wg_dc"] if duty_pct is None else duty_pct
    out = {name: np.full(len(d), np.nan) for name in outputs}
    for part in d.records() if parts is None else parts:
        rows = slice(part.start, part.stop)
        t = d["t"][rows] - d["t"][part.start]
        throttle = d["throttle"][rows] if "throttle" in d else np.full(t.size, 100.0)
        values = np.column_stack([d["N"][rows], throttle, duty_pct[rows], np.full(t.size, np.nan)])
        ambient = [float(np.median(d[name][rows])) if name in d else default
                   for name, default in (("p_amb", 101.3), ("T_amb", 298.0))]
        cols = simulate_open_loop(plant, Schedule(t, values, np.full(t.size, float(ramped))), float(t[-1]),
                                  sample_rate_Hz=d.fs_hz, conditions=Conditions(*ambient),
                                  outputs=("t",) + tuple(outputs))
        for name in outputs:
            out[name][rows] = np.interp(t, cols["t"], cols[name])
    return out
