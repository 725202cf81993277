"""A thin Python handle on the compiled tick, for loops driven from Python (bus ECU, experiments)."""

from ecuboost.controller.layout import OUT_FAULT, OUT_SAT, S_RESTART, TERM_NAMES, new_outputs, new_state, pack
from ecuboost.controller.learned import check_learned, learned_view
from ecuboost.controller.tick import reset, tick


class Controller:
    """One controller instance: packed ``params``, its ``state`` and last ``out`` (plain attributes)."""

    def __init__(self, cal, learned=None):
        """Pack calibration ``cal``, start from a bumpless initial state and the ``learned`` table (%; default zeros)."""
        self.cal = cal
        self.params = pack(cal)
        self.state = new_state(self.params)
        self.out = new_outputs()
        if learned is not None:
            self.learned = learned

    def step(self, r_kPa, y_kPa, N_rpm) -> float:
        """Advance one tick Ts with reference r, measured boost y (kPa) and speed N (rpm); return duty (%)."""
        return tick(self.params, self.state, self.out, r_kPa, y_kPa, N_rpm)

    def hold(self) -> None:
        """Keep the PID memory through an input outage; the next tick restarts only the derivative (as the fail-safe)."""
        self.state[S_RESTART] = 1.0

    def reset(self) -> None:
        """Forget the PID memory; the next tick starts bumplessly; the learned table stays."""
        reset(self.state)

    @property
    def learned(self):
        """The learned feedforward correction (%), one row per feedforward N, one column per p_ref (a view of the state)."""
        return learned_view(self.cal, self.state)

    @learned.setter
    def learned(self, table):
        """Replace the learned correction with ``table`` (%), checked against the calibration's map and bound."""
        self.learned[...] = check_learned(self.cal, table)

    @property
    def terms(self) -> dict:
        """Return the last tick's terms: u, u_ff, P, I, D, ff_learn [%], Kp [%/kPa], sat [-1/0/1], fault [bits]."""
        terms = dict(zip(TERM_NAMES, self.out.tolist()))
        terms["sat"], terms["fault"] = int(self.out[OUT_SAT]), int(self.out[OUT_FAULT])
        return terms
