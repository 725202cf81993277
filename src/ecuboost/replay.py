"""Replay logged controller inputs through the compiled tick, one CSV row per tick.

Input columns (measured-data schema): ``t`` (s), ``p_ref`` (kPa), ``p_ic`` (kPa, the measured
boost), ``N`` (rpm). The rows must be ticks at the calibration's ``Ts`` (within 1 %). Output
repeats them and adds ``wg_dc`` (%), ``u_ff``, ``P``, ``I``, ``D`` (%), ``Kp`` (%/kPa), ``sat``
(-1/0/1), ``fault`` (FAULT_* bits) and ``ff_learn`` (%, the learned feedforward correction).
NaN or out-of-range inputs are replayed as the ECU would see them: fail-safe duty and fault bits.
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
    """Fill result[k] with the outputs (OUT_*) of tick k over r, y (kPa) and N (rpm)."""
    for k in range(r_kPa.size):
        tick(params, state, result[k], r_kPa[k], y_kPa[k], N_rpm[k])


def check_tick_spacing(t, Ts, source):
    """Raise DataFormatError naming the first line whose time step (s) is not Ts within 1 %."""
    off = np.flatnonzero(np.abs(np.diff(t) - Ts) > TICK_TOLERANCE * Ts)
    if off.size:
        i = off[0] + 1
        raise DataFormatError(
            f"{source}: line {i + 2}, column 't': step {t[i] - t[i - 1]:.6g} s from the previous row, "
            f"the calibration tick is Ts = {Ts:g} s (rows must be ticks within 1 %)"
        )


def replay(cal, data, learned=None) -> dict:
    """Run the tick of calibration ``cal`` over MeasuredData ``data``; return the output columns (``learned``: the
    learned feedforward table (%) to start from, overwritten with the final one)."""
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
    """Replay log ``in_path`` (read per channel map ``channels``) with ``cal`` (and ``learned``, as in ``replay``), write CSV ``out_path``; return the columns."""
    data = read_log(in_path, channels=channels, record=record, required=INPUTS, dbc=dbc, signals=signals)
    columns = replay(cal, data, learned)
    write_measured(out_path, columns)
    return columns
