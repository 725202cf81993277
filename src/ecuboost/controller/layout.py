"""Array layouts of the controller: the packed parameter vector, the state and the outputs.

``params`` is one flat float64 array: a header of scalars at fixed indices ``P_*``, then the
tables at offsets stored in the header (as floats; the tick casts them to int):

- a gain table (Kp0, Ki, Kd, Tf) of length n at offset o: N axis [rpm] in ``params[o:o+n]``,
  values in ``params[o+n:o+2n]``; a scalar gain is a table of length 1;
- the feedforward map: p_ref axis [kPa] (n_p entries) at ``P_FF_P_OFF``, N axis [rpm] (n_N
  entries) at ``P_FF_N_OFF``, duty [%] row-major, one row per N, at ``P_FF_DUTY_OFF``.

``state`` (``S_*``) is the controller memory; ``out`` (``OUT_*``) holds the last tick's terms.
"""

import numpy as np

from ecuboost.errors import CalibrationError

P_TS = 0            # tick [s]
P_BETA_D = 1        # derivative setpoint weight [-]
P_U_LO = 2          # duty limits [%]
P_U_HI = 3
P_E1 = 4            # gain schedule error limits [kPa]
P_E2 = 5
P_KP_BETA = 6       # gain schedule factor [-]
P_OVERBOOST = 7     # overboost ceiling [kPa]
P_OB_HYST = 8       # overboost hysteresis [kPa]
P_FAILSAFE = 9      # fail-safe duty [%]
P_Y_MIN = 10        # valid measured boost [kPa]
P_Y_MAX = 11
P_R_MIN = 12        # valid reference [kPa]
P_R_MAX = 13
P_N_MIN = 14        # valid engine speed [rpm]
P_N_MAX = 15
P_KP_OFF = 16       # gain tables: offset, length
P_KP_LEN = 17
P_KI_OFF = 18
P_KI_LEN = 19
P_KD_OFF = 20
P_KD_LEN = 21
P_TF_OFF = 22
P_TF_LEN = 23
P_FF_P_OFF = 24     # feedforward map: axes and duty table
P_FF_P_LEN = 25
P_FF_N_OFF = 26
P_FF_N_LEN = 27
P_FF_DUTY_OFF = 28
P_I_BAND = 29       # integrator band: integrate only while |e| <= this [kPa]; inf = always
P_LAYOUT = 30       # layout marker, LAYOUT_ID
HEADER_LEN = 31
LAYOUT_ID = 20260002.0

S_I = 0             # integral term [%]
S_D = 1             # filtered derivative d_n of eq. 3.4 [kPa/s]
S_ED_PREV = 2       # previous derivative input e_d = beta_d*r - y [kPa]
S_RESTART = 3       # 1: next valid tick restarts the derivative memory (start, after a fault)
S_OVERBOOST = 4     # 1: overboost latched
STATE_LEN = 5

OUT_U = 0           # duty output [%]
OUT_U_FF = 1        # feedforward [%]
OUT_P = 2           # proportional term [%]
OUT_I = 3           # integral term [%]
OUT_D = 4           # derivative term [%]
OUT_KP = 5          # scheduled proportional gain Kp(e) [%/kPa]
OUT_SAT = 6         # +1 at or above u_hi (clamped), -1 at or below u_lo, 0 inside
OUT_FAULT = 7       # fault bit flags FAULT_*, as a float
OUT_LEN = 8

FAULT_Y_NONFINITE = 1    # measured boost y is NaN or infinite
FAULT_Y_RANGE = 2        # y outside protection.y_valid_kPa
FAULT_R_NONFINITE = 4    # reference r is NaN or infinite
FAULT_R_RANGE = 8        # r outside protection.r_valid_kPa
FAULT_N_NONFINITE = 16   # engine speed N is NaN or infinite
FAULT_N_RANGE = 32       # N outside protection.N_valid_rpm
FAULT_OVERBOOST = 64     # overboost latched: y went above overboost_kPa, not yet below the hysteresis
FAULT_NUMERIC = 128      # the PID sum overflowed (absurd gains); memory not committed


def _gain_table(gain):
    """Return a gain as its packed table: N axis [rpm] followed by values."""
    axis = gain.N if gain.N else (0.0,)
    return list(axis) + list(gain.value)


def pack(cal) -> np.ndarray:
    """Pack a Calibration into the flat float64 parameter vector read by ``tick``."""
    head = np.zeros(HEADER_LEN)
    head[P_TS] = cal.Ts
    head[P_BETA_D] = cal.beta_d
    head[P_U_LO], head[P_U_HI] = cal.u_lo, cal.u_hi
    head[P_E1], head[P_E2], head[P_KP_BETA] = cal.e1, cal.e2, cal.kp_beta
    head[P_OVERBOOST], head[P_OB_HYST] = cal.overboost_kPa, cal.overboost_hyst_kPa
    head[P_FAILSAFE] = cal.failsafe_duty
    head[P_I_BAND] = cal.i_band_kPa
    head[P_Y_MIN], head[P_Y_MAX] = cal.y_valid_kPa
    head[P_R_MIN], head[P_R_MAX] = cal.r_valid_kPa
    head[P_N_MIN], head[P_N_MAX] = cal.N_valid_rpm
    head[P_LAYOUT] = LAYOUT_ID
    body = []
    for gain, off, length in ((cal.Kp, P_KP_OFF, P_KP_LEN), (cal.Ki, P_KI_OFF, P_KI_LEN),
                              (cal.Kd, P_KD_OFF, P_KD_LEN), (cal.Tf, P_TF_OFF, P_TF_LEN)):
        head[off], head[length] = HEADER_LEN + len(body), len(gain.value)
        body += _gain_table(gain)
    head[P_FF_P_OFF], head[P_FF_P_LEN] = HEADER_LEN + len(body), len(cal.ff_p_ref)
    body += cal.ff_p_ref
    head[P_FF_N_OFF], head[P_FF_N_LEN] = HEADER_LEN + len(body), len(cal.ff_N)
    body += cal.ff_N
    head[P_FF_DUTY_OFF] = HEADER_LEN + len(body)
    body += [duty for row in cal.ff_duty for duty in row]
    return np.concatenate([head, np.asarray(body, dtype=np.float64)])


def check_params(params) -> None:
    """Raise CalibrationError unless ``params`` is a parameter vector made by ``pack``."""
    if (not isinstance(params, np.ndarray) or params.dtype != np.float64 or params.ndim != 1
            or params.size < HEADER_LEN or params[P_LAYOUT] != LAYOUT_ID):
        raise CalibrationError("controller parameters must be the float64 vector made by controller.pack(cal)")
    end = params[P_FF_DUTY_OFF] + params[P_FF_P_LEN] * params[P_FF_N_LEN]
    if end != params.size:
        raise CalibrationError(f"controller parameter vector has {params.size} entries, its header says {end:.0f}")


def new_state(params) -> np.ndarray:
    """Return a fresh controller state for ``params``: zero terms, bumpless first tick."""
    check_params(params)
    state = np.zeros(STATE_LEN)
    state[S_RESTART] = 1.0
    return state


def new_outputs() -> np.ndarray:
    """Return a zeroed output vector (indices OUT_*)."""
    return np.zeros(OUT_LEN)
