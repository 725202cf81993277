"""Controller array layouts from the specs: packed parameters, state and outputs (docs/controller.md).

``params``: header scalars at ``P_*``, then tables at ``P_<name>_OFF``/``_LEN`` (gain: N axis rpm
then values; feedforward: p_ref kPa, N rpm, duty % row-major per N). ``state``: ``S_*``, then the
learned table (%) from ``S_LEARNED``. ``out``: ``OUT_*``.
"""

import zlib

import numpy as np

from ecuboost.calibration.spec import FIELDS
from ecuboost.errors import CalibrationError

STATE_SLOTS = (
    ("I", "%", "integral term"),
    ("D", "kPa/s", "filtered derivative d_n of eq. 3.4"),
    ("ED_PREV", "kPa", "previous derivative input e_d = beta_d*r - y"),
    ("RESTART", "-", "1: the next valid tick restarts the derivative memory (start, after a fault)"),
    ("OVERBOOST", "-", "1: overboost latched"),
    ("R_HELD", "kPa", "reference where it last moved by more than feedforward_adaptation.band_kPa"),
    ("R_TIME", "s", "time the reference (and speed) have stayed within the adaptation's bands of R_HELD, N_HELD"),
    ("N_HELD", "rpm", "speed where the reference or the speed last moved beyond the adaptation's bands"),
)
"""Controller memory slots S_<name>: name, unit, meaning; the learned table follows them."""

OUTPUT_SLOTS = (
    ("U", "u", "%", "duty output"),
    ("U_FF", "u_ff", "%", "feedforward: map plus learned correction"),
    ("P", "P", "%", "proportional term"),
    ("I", "I", "%", "integral term"),
    ("D", "D", "%", "derivative term"),
    ("KP", "Kp", "%/kPa", "scheduled proportional gain Kp(e)"),
    ("SAT", "sat", "-", "+1 at or above u_hi (clamped), -1 at or below u_lo, 0 inside"),
    ("FAULT", "fault", "-", "fault bit flags FAULT_*, as a float"),
    ("FF_LEARN", "ff_learn", "%", "learned feedforward correction at the operating point (part of u_ff)"),
)
"""Output slots OUT_<name>: name, term name (Controller.terms, replay columns), unit, meaning."""

SCALAR_FIELDS = tuple(f for f in FIELDS if f.packed and not f.is_table)
TABLE_FIELDS = tuple(f for f in FIELDS if f.packed and f.is_table)
HEADER_NAMES = (tuple(name for f in SCALAR_FIELDS for name in f.packed)
                + tuple(f"{f.packed[0]}_{part}" for f in TABLE_FIELDS for part in ("OFF", "LEN")) + ("LAYOUT",))
"""Header slot names in order: P_<name> is the index of each."""

# header slots P_<name> in HEADER_NAMES order (tests/test_controller_layout.py checks them against the spec)
P_TS = 0
P_BETA_D = 1
P_U_LO = 2
P_U_HI = 3
P_E1 = 4
P_E2 = 5
P_KP_BETA = 6
P_KP_BETA_NEG = 7
P_INT_ON = 8
P_KI_E1 = 9
P_KI_E2 = 10
P_KI_BETA = 11
P_KI_AFTER = 12
P_I_LIM_REL = 13
P_I_LIM_PCT = 14
P_ADAPT_ON = 15
P_ADAPT_RATE = 16
P_ADAPT_BAND = 17
P_ADAPT_LIMIT = 18
P_ADAPT_BAND_N = 19
P_ADAPT_SETTLE = 20
P_OVERBOOST = 21
P_OB_HYST = 22
P_FAILSAFE = 23
P_Y_MIN = 24
P_Y_MAX = 25
P_R_MIN = 26
P_R_MAX = 27
P_N_MIN = 28
P_N_MAX = 29
P_KP_OFF = 30
P_KP_LEN = 31
P_KI_OFF = 32
P_KI_LEN = 33
P_KD_OFF = 34
P_KD_LEN = 35
P_TF_OFF = 36
P_TF_LEN = 37
P_I_BAND_OFF = 38
P_I_BAND_LEN = 39
P_I_LEAD_OFF = 40
P_I_LEAD_LEN = 41
P_FF_P_OFF = 42
P_FF_P_LEN = 43
P_FF_N_OFF = 44
P_FF_N_LEN = 45
P_FF_DUTY_OFF = 46
P_FF_DUTY_LEN = 47
P_LAYOUT = 48
# state slots S_<name> of STATE_SLOTS
S_I = 0
S_D = 1
S_ED_PREV = 2
S_RESTART = 3
S_OVERBOOST = 4
S_R_HELD = 5
S_R_TIME = 6
S_N_HELD = 7
# output slots OUT_<name> of OUTPUT_SLOTS
OUT_U = 0
OUT_U_FF = 1
OUT_P = 2
OUT_I = 3
OUT_D = 4
OUT_KP = 5
OUT_SAT = 6
OUT_FAULT = 7
OUT_FF_LEARN = 8
HEADER_LEN = len(HEADER_NAMES)
STATE_LEN = len(STATE_SLOTS)
S_LEARNED = STATE_LEN
"""Index of the first learned-correction cell in ``state``."""
OUT_LEN = len(OUTPUT_SLOTS)
TERM_NAMES = tuple(term for _, term, *_ in OUTPUT_SLOTS)
LAYOUT_ID = float(zlib.crc32(" ".join(HEADER_NAMES).encode()))
"""Marker in params[P_LAYOUT]: changes with the header layout, so a stale vector is refused."""

FAULT_Y_NONFINITE = 1    # measured boost y is NaN or infinite
FAULT_Y_RANGE = 2        # y outside protection.y_valid_kPa
FAULT_R_NONFINITE = 4    # reference r is NaN or infinite
FAULT_R_RANGE = 8        # r outside protection.r_valid_kPa
FAULT_N_NONFINITE = 16   # engine speed N is NaN or infinite
FAULT_N_RANGE = 32       # N outside protection.N_valid_rpm
FAULT_OVERBOOST = 64     # overboost latched: y went above overboost_kPa, not yet below the hysteresis
FAULT_NUMERIC = 128      # the PID sum overflowed (absurd gains); memory not committed


def pack(cal) -> np.ndarray:
    """Calibration packed into the float64 vector ``tick`` reads."""
    head = [value for f in SCALAR_FIELDS for value in f.rule.pack(getattr(cal, f.attr))]
    body, places = [], []
    for f in TABLE_FIELDS:
        value = getattr(cal, f.attr)
        places += [len(HEADER_NAMES) + len(body), f.rule.length(value)]
        body += f.rule.pack(value)
    return np.asarray(head + places + [LAYOUT_ID] + body, dtype=np.float64)


def check_params(params) -> None:
    """CalibrationError unless ``params`` came from ``pack``."""
    if (not isinstance(params, np.ndarray) or params.dtype != np.float64 or params.ndim != 1
            or params.size < HEADER_LEN or params[P_LAYOUT] != LAYOUT_ID):
        raise CalibrationError("controller parameters must be the float64 vector made by controller.pack(cal)")
    end = params[P_FF_DUTY_OFF] + params[P_FF_DUTY_LEN]
    if end != params.size:
        raise CalibrationError(f"controller parameter vector has {params.size} entries, its header says {end:.0f}")


def new_state(params) -> np.ndarray:
    """Fresh state for ``params``: zeros, bumpless first tick."""
    check_params(params)
    state = np.zeros(STATE_LEN + int(params[P_FF_DUTY_LEN]))
    state[S_RESTART] = 1.0
    return state


def new_outputs() -> np.ndarray:
    """Zeroed output vector (OUT_*)."""
    return np.zeros(OUT_LEN)
