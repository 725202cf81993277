"""The plant model run open loop on a record's own logged inputs."""

import numpy as np

from ecuboost.plant.conditions import Conditions
from ecuboost.sim.schedule import Schedule
from ecuboost.sim.simulate import simulate_open_loop


def plant_on_record(plant, data, outputs, duty_pct=None, ramped=True, parts=None):
    """{output: series} of ``plant`` on the logged inputs of ``parts``, warmed up at the median ambient per record."""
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
