"""The calibration schema, once: reader, writer, docs table and packed vector derive from it."""

import math
from dataclasses import dataclass

from ecuboost.calibration.rules import Axis, Flag, Gain, GainRule, Grid, Number, Reciprocal, Span, Text


class Required:
    """Default marker of a key every file must give."""

    def __repr__(self):
        return "REQUIRED"


REQUIRED = Required()


@dataclass(frozen=True)
class SameAs:
    """Default: another field's value."""

    key: str


@dataclass(frozen=True)
class Section:
    """A TOML table; an optional one may be left out."""

    name: str
    comment: str
    optional: bool = False


@dataclass(frozen=True)
class Field:
    """One key: dotted ``key``, attribute, unit, rule, comment, default, packing."""

    key: str
    attr: str
    unit: str
    rule: object
    comment: str
    default: object = REQUIRED
    packed: tuple = ()
    """Header slot names (P_<name>) of a scalar, flag or span; for a table, its one name (P_<name>_OFF/_LEN)."""

    @property
    def section(self) -> str:
        """Section name ("" at top level)."""
        return self.key.rpartition(".")[0]

    @property
    def name(self) -> str:
        """Key within its section."""
        return self.key.rpartition(".")[2]

    @property
    def required(self) -> bool:
        """Whether a file must give it (in a present section)."""
        return self.default is REQUIRED

    @property
    def is_table(self) -> bool:
        """Whether it packs as a table (gain, axis, grid)."""
        return isinstance(self.rule, (GainRule, Axis, Grid))


SECTIONS = (
    Section("pid", "discrete PID of thesis ch. 3; gains a number or a table over N [rpm], clamped at the ends"),
    Section("gain_schedule", "thesis 4.2.1: Kp0 for |e| <= e1, linear to kp_beta*Kp0 (e > 0) or "
                             "kp_beta_neg*Kp0 (e < 0) at |e| = e2, constant beyond"),
    Section("integral", "integral action without a dead zone: Ki scheduled on |e|, the integral bounded around the "
                        "feedforward and by the duty limits (absent: the pid.i_band_kPa integrator)", optional=True),
    Section("feedforward", "steady-state duty map FF(p_ref, N), bilinear, clamped at the edges"),
    Section("feedforward_adaptation", "learned correction of the feedforward map, fed from the integral "
                                      "while on target", optional=True),
    Section("protection", "input checks and fail-safe"),
)

DUTY = Number(minimum="pid.u_lo", maximum="pid.u_hi")

FIELDS = (
    Field("Ts", "Ts", "s", Number(above=0.0), "controller tick", packed=("TS",)),
    Field("notes", "notes", "", Text(), "free text (provenance)", default=""),
    Field("pid.Kp", "Kp", "%/kPa", GainRule(), "proportional gain Kp0", packed=("KP",)),
    Field("pid.Ki", "Ki", "%/(kPa s)", GainRule(), "integral gain", packed=("KI",)),
    Field("pid.Kd", "Kd", "% s/kPa", GainRule(), "derivative gain", packed=("KD",)),
    Field("pid.Tf", "Tf", "s", GainRule(), "derivative filter time constant (the N of eq. 3.4)", packed=("TF",)),
    Field("pid.beta_d", "beta_d", "", Number(minimum=0.0, maximum=1.0),
          "derivative setpoint weight: e_d = beta_d*r - y (0: derivative on measurement)", packed=("BETA_D",)),
    Field("pid.i_band_kPa", "i_band_kPa", "kPa", GainRule(Number(above=0.0, off_at_inf=True)),
          "integrator band: integrate only while |e| <= i_band_kPa at N (absent: always)",
          default=Gain((), (math.inf,)), packed=("I_BAND",)),
    Field("pid.u_lo", "u_lo", "%", Number(minimum=0.0, below="pid.u_hi"), "lowest duty", packed=("U_LO",)),
    Field("pid.u_hi", "u_hi", "%", Number(maximum=100.0), "highest duty", packed=("U_HI",)),
    Field("gain_schedule.e1", "e1", "kPa", Number(minimum=0.0), "error up to which Kp = Kp0", packed=("E1",)),
    Field("gain_schedule.e2", "e2", "kPa", Number(above="gain_schedule.e1"),
          "error from which Kp is the full factor times Kp0", packed=("E2",)),
    Field("gain_schedule.kp_beta", "kp_beta", "", Number(minimum=0.0),
          "factor for e > 0 (boost below reference); 1 switches the schedule off", packed=("KP_BETA",)),
    Field("gain_schedule.kp_beta_neg", "kp_beta_neg", "", Number(minimum=0.0),
          "factor for e < 0 (boost above reference)", default=SameAs("gain_schedule.kp_beta"),
          packed=("KP_BETA_NEG",)),
    Field("integral.enabled", "int_enabled", "", Flag(),
          "integrate at every error, Ki scheduled on |e|, bounded (false: the pid.i_band_kPa integrator)",
          default=False, packed=("INT_ON",)),
    Field("integral.ki_e1_kPa", "ki_e1", "kPa", Number(minimum=0.0), "error up to which the integral gain is Ki",
          default=5.0, packed=("KI_E1",)),
    Field("integral.ki_e2_kPa", "ki_e2", "kPa", Number(above="integral.ki_e1_kPa"),
          "error from which the integral gain is ki_beta*Ki (linear between)", default=15.0, packed=("KI_E2",)),
    Field("integral.ki_beta", "ki_beta", "", Number(minimum=0.0),
          "integral gain factor at large errors (MED17-style: > 1 integrates faster far from target)", default=1.0,
          packed=("KI_BETA",)),
    Field("integral.ki_after_s", "ki_after_s", "s", Number(minimum=0.0),
          "the |e| schedule of Ki acts once the reference has stayed within feedforward_adaptation.band_kPa for "
          "ki_after_s (before: Ki)", default=0.0, packed=("KI_AFTER",)),
    Field("integral.lead_s", "i_lead_s", "s", GainRule(),
          "integrate the error predicted lead_s ahead, e + lead_s*d_n (d_n of eq. 3.4): a clean approach to the "
          "reference leaves the integral where it was (0: integrate e)", default=Gain((), (0.0,)), packed=("I_LEAD",)),
    Field("integral.limit_rel", "i_limit_rel", "", Number(minimum=0.0),
          "integral bound as a share of the feedforward duty: |I| <= limit_rel*u_ff + limit_pct", default=0.5,
          packed=("I_LIM_REL",)),
    Field("integral.limit_pct", "i_limit_pct", "%", Number(minimum=0.0, maximum=100.0),
          "integral bound margin: |I| <= limit_rel*u_ff + limit_pct, and u_lo <= u_ff + I <= u_hi", default=10.0,
          packed=("I_LIM_PCT",)),
    Field("feedforward.p_ref", "ff_p_ref", "kPa", Axis(), "boost reference axis", packed=("FF_P",)),
    Field("feedforward.N", "ff_N", "rpm", Axis(), "engine speed axis", packed=("FF_N",)),
    Field("feedforward.duty", "ff_duty", "%", Grid("feedforward.N", "feedforward.p_ref", DUTY),
          "duty that holds p_ref in steady state", packed=("FF_DUTY",)),
    Field("feedforward_adaptation.enabled", "adapt_enabled", "", Flag(),
          "learn a correction of the feedforward map (false: the tick without adaptation)", default=False,
          packed=("ADAPT_ON",)),
    Field("feedforward_adaptation.rate_per_s", "adapt_rate_per_s", "1/s",
          Number(minimum=0.0, maximum=Reciprocal("Ts")),
          "share of the integral moved into the learned table per second while learning", default=0.2,
          packed=("ADAPT_RATE",)),
    Field("feedforward_adaptation.band_kPa", "adapt_band_kPa", "kPa", Number(above=0.0),
          "learn only while |e| <= band_kPa, the duty is not saturated and there is no fault", default=3.0,
          packed=("ADAPT_BAND",)),
    Field("feedforward_adaptation.limit_pct", "adapt_limit_pct", "%", Number(minimum=0.0, maximum=100.0),
          "bound of each learned cell: -limit_pct ... +limit_pct", default=10.0, packed=("ADAPT_LIMIT",)),
    Field("feedforward_adaptation.band_rpm", "adapt_band_rpm", "rpm", Number(above=0.0, off_at_inf=True),
          "a speed move beyond band_rpm restarts the hold of settle_s (and of integral.ki_after_s) like a "
          "reference move beyond band_kPa (absent: only the reference)", default=math.inf, packed=("ADAPT_BAND_N",)),
    Field("feedforward_adaptation.settle_s", "adapt_settle_s", "s", Number(minimum=0.0),
          "learn only once the reference has stayed within band_kPa for settle_s (no learning in reference transients)",
          default=0.0, packed=("ADAPT_SETTLE",)),
    Field("protection.overboost_kPa", "overboost_kPa", "kPa", Number(),
          "measured boost above this forces failsafe_duty ...", packed=("OVERBOOST",)),
    Field("protection.overboost_hyst_kPa", "overboost_hyst_kPa", "kPa", Number(minimum=0.0),
          "... until it falls below overboost_kPa - overboost_hyst_kPa", packed=("OB_HYST",)),
    Field("protection.failsafe_duty", "failsafe_duty", "%", DUTY,
          "output on bad input or overboost (0: wastegate at spring pressure)", packed=("FAILSAFE",)),
    Field("protection.y_valid_kPa", "y_valid_kPa", "kPa", Span(), "accepted measured boost p_ic",
          packed=("Y_MIN", "Y_MAX")),
    Field("protection.r_valid_kPa", "r_valid_kPa", "kPa", Span(), "accepted boost reference",
          packed=("R_MIN", "R_MAX")),
    Field("protection.N_valid_rpm", "N_valid_rpm", "rpm", Span(), "accepted engine speed",
          packed=("N_MIN", "N_MAX")),
)
"""Every calibration key, in file order."""
