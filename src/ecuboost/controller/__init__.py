"""Boost controller core: packed parameters (``layout``), compiled tick, Python handle, learned table."""

from ecuboost.controller.layout import (
    FAULT_N_NONFINITE, FAULT_N_RANGE, FAULT_NUMERIC, FAULT_OVERBOOST, FAULT_R_NONFINITE, FAULT_R_RANGE,
    FAULT_Y_NONFINITE, FAULT_Y_RANGE, OUT_D, OUT_FAULT, OUT_FF_LEARN, OUT_I, OUT_KP, OUT_LEN, OUT_P, OUT_SAT,
    OUT_U, OUT_U_FF, S_LEARNED, STATE_LEN, new_outputs, new_state, pack,
)
from ecuboost.controller.learned import (
    check_learned, folded, learned_view, read_learned, start_table, write_learned, zero_table,
)
from ecuboost.controller.stepper import Controller
from ecuboost.controller.tick import reset, tick

__all__ = [
    "Controller", "pack", "new_state", "new_outputs", "tick", "reset",
    "read_learned", "write_learned", "start_table", "folded", "zero_table", "check_learned", "learned_view",
    "OUT_U", "OUT_U_FF", "OUT_P", "OUT_I", "OUT_D", "OUT_KP", "OUT_SAT", "OUT_FAULT", "OUT_FF_LEARN", "OUT_LEN",
    "STATE_LEN", "S_LEARNED", "FAULT_Y_NONFINITE", "FAULT_Y_RANGE", "FAULT_R_NONFINITE", "FAULT_R_RANGE",
    "FAULT_N_NONFINITE", "FAULT_N_RANGE", "FAULT_OVERBOOST", "FAULT_NUMERIC",
]
