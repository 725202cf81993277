"""Python handle on the compiled tick (bus ECU, experiments)."""

from ecuboost.controller.layout import OUT_FAULT, OUT_SAT, S_RESTART, TERM_NAMES, new_outputs, new_state, pack
from ecuboost.controller.learned import check_learned, learned_view
from ecuboost.controller.tick import reset, tick


class Controller:
    """One controller: packed ``params``, ``state``, last ``out``."""

    def __init__(self, cal, learned=None):
        """Pack ``cal``; bumpless state with ``learned`` table (%; default zeros)."""
        self.cal = cal
        self.params = pack(cal)
        self.state = new_state(self.params)
        self.out = new_outputs()
        if learned is not None:
            self.learned = learned

    def step(self, r_kPa, y_kPa, N_rpm) -> float:
        """One tick Ts at r, y (kPa), N (rpm); duty (%)."""
        return tick(self.params, self.state, self.out, r_kPa, y_kPa, N_rpm)

    def hold(self) -> None:
        """Keep PID memory through an input outage; next tick restarts the derivative only."""
        self.state[S_RESTART] = 1.0

    def reset(self) -> None:
        """Forget PID memory, bumpless; the learned table stays."""
        reset(self.state)

    @property
    def learned(self):
        """Learned correction (%), N rows x p_ref columns, a view of the state."""
        return learned_view(self.cal, self.state)

    @learned.setter
    def learned(self, table):
        """Replace the learned correction by ``table`` (%), checked against the calibration."""
        self.learned[...] = check_learned(self.cal, table)

    @property
    def terms(self) -> dict:
        """Last terms: u, u_ff, P, I, D, ff_learn (%), Kp (%/kPa), sat (-1/0/1), fault bits."""
        terms = dict(zip(TERM_NAMES, self.out.tolist()))
        terms["sat"], terms["fault"] = int(self.out[OUT_SAT]), int(self.out[OUT_FAULT])
        return terms
