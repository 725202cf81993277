"""A thin Python handle on the compiled tick, for loops driven from Python (bus ECU, experiments)."""

from ecuboost.controller.layout import (
    OUT_D, OUT_FAULT, OUT_I, OUT_KP, OUT_P, OUT_SAT, OUT_U, OUT_U_FF, new_outputs, new_state, pack,
)
from ecuboost.controller.tick import reset, tick


class Controller:
    """One controller instance: packed ``params``, its ``state`` and last ``out`` (plain attributes)."""

    def __init__(self, cal):
        """Pack calibration ``cal`` and start from a bumpless initial state."""
        self.cal = cal
        self.params = pack(cal)
        self.state = new_state(self.params)
        self.out = new_outputs()

    def step(self, r_kPa, y_kPa, N_rpm) -> float:
        """Advance one tick Ts with reference r, measured boost y (kPa) and speed N (rpm); return duty (%)."""
        return tick(self.params, self.state, self.out, r_kPa, y_kPa, N_rpm)

    def reset(self) -> None:
        """Forget the controller memory; the next tick starts bumplessly."""
        reset(self.state)

    @property
    def terms(self) -> dict:
        """Return the last tick's terms: u, u_ff, P, I, D [%], Kp [%/kPa], sat [-1/0/1], fault [bits]."""
        o = self.out
        return {"u": o[OUT_U], "u_ff": o[OUT_U_FF], "P": o[OUT_P], "I": o[OUT_I], "D": o[OUT_D],
                "Kp": o[OUT_KP], "sat": int(o[OUT_SAT]), "fault": int(o[OUT_FAULT])}
