"""Logged inputs t (s), p_ref, p_ic (kPa), N (rpm) replayed through the tick, a row per Ts.

Outputs add wg_dc and every controller term; bad inputs give fail-safe duty and fault bits.
"""

import numpy as np

from ecuboost.numeric.compiled import array_kernel
from ecuboost.controller import OUT_LEN, OUT_U, check_learned, learned_view, new_state, pack, tick
from ecuboost.controller.layout import TERM_NAMES
from ecuboost.errors import DataFormatError
from ecuboost.logs import read_log
from ecuboost.measured import write_measured

INPUTS = ("t", "p_ref", "p_ic", "N")
TERMS = {("wg_dc" if index == OUT_U else name): index for index, name in enumerate(TERM_NAMES)}
"""Output column -> OUT_* index: every controller term, the duty as wg_dc."""
TICK_TOLERANCE = 0.01
"""Largest accepted deviation of a time step from Ts, relative to Ts."""


@array_kernel
def run_ticks(params, state, r_kPa, y_kPa, N_rpm, result):
    """result[k] = outputs (OUT_*) of tick k over r, y (kPa), N (rpm)."""
    for k in range(r_kPa.size):
        tick(params, state, result[k], r_kPa[k], y_kPa[k], N_rpm[k])


def check_tick_spacing(t, Ts, source):
    """DataFormatError naming the first line whose step (s) is not Ts within 1 %."""
    off = np.flatnonzero(np.abs(np.diff(t) - Ts) > TICK_TOLERANCE * Ts)
    if off.size:
        i = off[0] + 1
        raise DataFormatError(
            f"{source}: line {i + 2}, column 't': step {t[i] - t[i - 1]:.6g} s from the previous row, "
            f"the calibration tick is Ts = {Ts:g} s (rows must be ticks within 1 %)"
        )


def replay(cal, data, learned=None) -> dict:
    """Output columns of ``cal``'s tick over ``data``; ``learned`` (%) in and out."""
    missing = [name for name in INPUTS if name not in data]
    if missing:
        raise DataFormatError(f"{data.source}: line 1: missing required columns {missing}")
    check_tick_spacing(data["t"], cal.Ts, data.source)
    params = pack(cal)
    result = np.empty((len(data), OUT_LEN))
    state = new_state(params)
    if learned is not None:
        learned_view(cal, state)[...] = check_learned(cal, learned)
    run_ticks(params, state, data["p_ref"], data["p_ic"], data["N"], result)
    if learned is not None:
        learned[...] = learned_view(cal, state)
    columns = {name: data[name] for name in INPUTS}
    columns.update({name: result[:, index] for name, index in TERMS.items()})
    return columns


def replay_file(cal, in_path, out_path, learned=None, channels=None, record=None, dbc=None, signals=None) -> dict:
    """Replay log ``in_path`` (map ``channels``) with ``cal`` into CSV ``out_path``; the columns."""
    data = read_log(in_path, channels=channels, record=record, required=INPUTS, dbc=dbc, signals=signals)
    columns = replay(cal, data, learned)
    write_measured(out_path, columns)
    return columns
