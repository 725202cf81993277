"""Controller calibration files: TOML in, validated frozen :class:`Calibration` out, and back.

One file per calibration. Layout (units in brackets; docs/controller.md has the full reference)::

    Ts = 0.01                         # controller tick [s]
    notes = "..."                     # optional free text (provenance)
    [pid]
    Kp = 1.0                          # [%/kPa]; scalar or {N = [...], value = [...]} over N [rpm]
    Ki = 0.5                          # [%/(kPa s)], same forms
    Kd = 0.05                         # [% s/kPa], same forms
    Tf = 0.05                         # derivative filter time constant [s], same forms
    beta_d = 0.0                      # setpoint weight of the derivative, 0..1
    i_band_kPa = 8.0                  # optional: integrate only while |e| <= i_band_kPa [kPa]; absent = always
    u_lo = 0.0                        # duty limits [%]
    u_hi = 100.0
    [gain_schedule]                   # thesis 4.2.1: Kp0 for |e| <= e1, rising to kp_beta*Kp0 at e2
    e1 = 10.0                         # [kPa]
    e2 = 30.0                         # [kPa]
    kp_beta = 2.0                     # [-]; 1 turns the schedule off
    [feedforward]
    p_ref = [...]                     # axis [kPa], strictly increasing
    N = [...]                         # axis [rpm], strictly increasing
    duty = [[...], ...]               # one row per N, one column per p_ref [%]
    [protection]
    overboost_kPa = 250.0             # y above this forces the fail-safe duty ...
    overboost_hyst_kPa = 10.0         # ... until y < overboost_kPa - overboost_hyst_kPa
    failsafe_duty = 0.0               # [%], within u_lo..u_hi
    y_valid_kPa = [20.0, 400.0]       # accepted measured boost
    r_valid_kPa = [80.0, 300.0]       # accepted reference
    N_valid_rpm = [500.0, 8000.0]     # accepted engine speed
"""

import math
import numbers
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import tomli_w

from ecuboost.errors import CalibrationError
from ecuboost.tomlfile import read_toml


@dataclass(frozen=True)
class Gain:
    """A controller gain over engine speed: ``value`` per ``N`` [rpm]; a scalar has ``N == ()``."""

    N: tuple
    value: tuple

    @property
    def is_scalar(self) -> bool:
        """Tell whether the gain is one number independent of N."""
        return not self.N


@dataclass(frozen=True)
class Calibration:
    """A validated controller calibration (units as in the module docstring)."""

    Ts: float
    Kp: Gain
    Ki: Gain
    Kd: Gain
    Tf: Gain
    beta_d: float
    u_lo: float
    u_hi: float
    e1: float
    e2: float
    kp_beta: float
    ff_p_ref: tuple
    ff_N: tuple
    ff_duty: tuple
    overboost_kPa: float
    overboost_hyst_kPa: float
    failsafe_duty: float
    y_valid_kPa: tuple
    r_valid_kPa: tuple
    N_valid_rpm: tuple
    i_band_kPa: float = math.inf
    notes: str = ""
    source: str = "<dict>"

    @classmethod
    def from_dict(cls, d, source="<dict>") -> "Calibration":
        """Validate a parsed calibration mapping; raise CalibrationError naming ``source`` and the key."""
        return _Reader(source).calibration(d)

    def updated(self, changes, source=None) -> "Calibration":
        """Return a validated copy with ``changes`` (file layout, e.g. {"pid": {"Kp": 2.0}}) merged in."""
        return Calibration.from_dict(_merged(self.to_dict(), changes), self.source if source is None else source)

    def to_dict(self) -> dict:
        """Return the calibration as a TOML-ready mapping (the file layout)."""
        return {
            "Ts": self.Ts,
            **({"notes": self.notes} if self.notes else {}),
            "pid": {
                "Kp": _gain_to_toml(self.Kp),
                "Ki": _gain_to_toml(self.Ki),
                "Kd": _gain_to_toml(self.Kd),
                "Tf": _gain_to_toml(self.Tf),
                "beta_d": self.beta_d,
                "u_lo": self.u_lo,
                "u_hi": self.u_hi,
                **({"i_band_kPa": self.i_band_kPa} if math.isfinite(self.i_band_kPa) else {}),
            },
            "gain_schedule": {"e1": self.e1, "e2": self.e2, "kp_beta": self.kp_beta},
            "feedforward": {
                "p_ref": list(self.ff_p_ref),
                "N": list(self.ff_N),
                "duty": [list(row) for row in self.ff_duty],
            },
            "protection": {
                "overboost_kPa": self.overboost_kPa,
                "overboost_hyst_kPa": self.overboost_hyst_kPa,
                "failsafe_duty": self.failsafe_duty,
                "y_valid_kPa": list(self.y_valid_kPa),
                "r_valid_kPa": list(self.r_valid_kPa),
                "N_valid_rpm": list(self.N_valid_rpm),
            },
        }


def _merged(base, changes):
    """Return ``base`` with ``changes`` merged in: sections ([pid], ...) key by key, other values replaced."""
    merged = dict(base)
    for key, value in changes.items():
        if key in _SECTIONS and isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = {**merged[key], **value}
        else:
            merged[key] = value
    return merged


def _gain_to_toml(gain):
    """Return a gain as a TOML value: a number, or {N = [...], value = [...]}."""
    if gain.is_scalar:
        return gain.value[0]
    return {"N": list(gain.N), "value": list(gain.value)}


_SECTIONS = {
    "pid": ("Kp", "Ki", "Kd", "Tf", "beta_d", "u_lo", "u_hi"),
    "gain_schedule": ("e1", "e2", "kp_beta"),
    "feedforward": ("p_ref", "N", "duty"),
    "protection": ("overboost_kPa", "overboost_hyst_kPa", "failsafe_duty",
                   "y_valid_kPa", "r_valid_kPa", "N_valid_rpm"),
}
_OPTIONAL_KEYS = {"pid": ("i_band_kPa",)}
_TOP = ("Ts",)
_OPTIONAL_TOP = ("notes",)


class _Reader:
    """Checks one calibration mapping; every error names the file and the dotted key."""

    def __init__(self, source):
        self.source = str(source)

    def fail(self, key, text):
        """Raise CalibrationError for ``key`` in this file."""
        raise CalibrationError(f"{self.source}: {key}: {text}")

    def keys(self, table, prefix, required, optional=()):
        """Check that ``table`` has exactly the ``required`` keys (plus any ``optional``)."""
        if not isinstance(table, dict):
            self.fail(prefix.rstrip("."), "must be a table")
        for key in required:
            if key not in table:
                self.fail(prefix + key, "missing key")
        for key in table:
            if key not in required and key not in optional:
                self.fail(prefix + key, f"unknown key (allowed: {', '.join(required + optional)})")

    def number(self, value, key, minimum=None, maximum=None, above=None):
        """Return ``value`` as a finite float within the given limits."""
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            self.fail(key, f"must be a number, got {value!r}")
        value = float(value)
        if not math.isfinite(value):
            self.fail(key, f"must be finite, got {value!r}")
        if minimum is not None and value < minimum:
            self.fail(key, f"must be >= {minimum}, got {value!r}")
        if maximum is not None and value > maximum:
            self.fail(key, f"must be <= {maximum}, got {value!r}")
        if above is not None and value <= above:
            self.fail(key, f"must be > {above}, got {value!r}")
        return value

    def numbers(self, value, key, minimum=None, maximum=None):
        """Return a non-empty list of finite numbers as a tuple of floats."""
        if not isinstance(value, (list, tuple)) or not value:
            self.fail(key, f"must be a non-empty list of numbers, got {value!r}")
        return tuple(self.number(v, f"{key}[{i}]", minimum, maximum) for i, v in enumerate(value))

    def axis(self, value, key, minimum=None):
        """Return a strictly increasing axis (no duplicates) as a tuple of floats."""
        axis = self.numbers(value, key, minimum)
        for i in range(1, len(axis)):
            if axis[i] <= axis[i - 1]:
                word = "duplicate" if axis[i] == axis[i - 1] else "unsorted"
                self.fail(key, f"axis must be strictly increasing ({word} value {axis[i]!r} at index {i})")
        return axis

    def span(self, value, key):
        """Return a [lo, hi] range with lo < hi."""
        pair = self.numbers(value, key)
        if len(pair) != 2 or pair[0] >= pair[1]:
            self.fail(key, f"must be [lo, hi] with lo < hi, got {value!r}")
        return pair

    def gain(self, value, key):
        """Return a non-negative gain: a number, or a table {N = [...], value = [...]} over N (rpm)."""
        if isinstance(value, dict):
            self.keys(value, key + ".", ("N", "value"))
            axis = self.axis(value["N"], key + ".N")
            values = self.numbers(value["value"], key + ".value", minimum=0.0)
            if len(values) != len(axis):
                self.fail(key + ".value", f"has {len(values)} entries, {key}.N has {len(axis)}")
            return Gain(axis, values)
        return Gain((), (self.number(value, key, minimum=0.0),))

    def duty_table(self, value, key, rows, columns, u_lo, u_hi):
        """Return the feedforward duty table (%): ``rows`` lists of ``columns`` numbers in [u_lo, u_hi]."""
        if not isinstance(value, (list, tuple)) or len(value) != rows:
            got = len(value) if isinstance(value, (list, tuple)) else repr(value)
            self.fail(key, f"must have one row per feedforward.N entry ({rows}), got {got}")
        table = []
        for i, row in enumerate(value):
            row = self.numbers(row, f"{key}[{i}]", u_lo, u_hi)
            if len(row) != columns:
                self.fail(f"{key}[{i}]", f"has {len(row)} columns, feedforward.p_ref has {columns}")
            table.append(row)
        return tuple(table)

    def calibration(self, d):
        """Return the validated Calibration of mapping ``d``."""
        self.keys(d, "", _TOP + tuple(_SECTIONS), _OPTIONAL_TOP)
        for name, keys in _SECTIONS.items():
            self.keys(d[name], name + ".", keys, _OPTIONAL_KEYS.get(name, ()))
        notes = d.get("notes", "")
        if not isinstance(notes, str):
            self.fail("notes", "must be a string")
        pid, sched, ff, prot = d["pid"], d["gain_schedule"], d["feedforward"], d["protection"]
        u_lo = self.number(pid["u_lo"], "pid.u_lo")
        u_hi = self.number(pid["u_hi"], "pid.u_hi")
        if u_lo >= u_hi:
            self.fail("pid.u_lo", f"must be < pid.u_hi ({u_hi!r}), got {u_lo!r}")
        e1 = self.number(sched["e1"], "gain_schedule.e1", minimum=0.0)
        e2 = self.number(sched["e2"], "gain_schedule.e2")
        if e2 <= e1:
            self.fail("gain_schedule.e2", f"must be > gain_schedule.e1 ({e1!r}), got {e2!r}")
        ff_p = self.axis(ff["p_ref"], "feedforward.p_ref")
        ff_N = self.axis(ff["N"], "feedforward.N")
        overboost = self.number(prot["overboost_kPa"], "protection.overboost_kPa")
        return Calibration(
            Ts=self.number(d["Ts"], "Ts", above=0.0),
            Kp=self.gain(pid["Kp"], "pid.Kp"),
            Ki=self.gain(pid["Ki"], "pid.Ki"),
            Kd=self.gain(pid["Kd"], "pid.Kd"),
            Tf=self.gain(pid["Tf"], "pid.Tf"),
            beta_d=self.number(pid["beta_d"], "pid.beta_d", minimum=0.0, maximum=1.0),
            u_lo=u_lo,
            u_hi=u_hi,
            e1=e1,
            e2=e2,
            kp_beta=self.number(sched["kp_beta"], "gain_schedule.kp_beta", minimum=0.0),
            ff_p_ref=ff_p,
            ff_N=ff_N,
            ff_duty=self.duty_table(ff["duty"], "feedforward.duty", len(ff_N), len(ff_p), u_lo, u_hi),
            overboost_kPa=overboost,
            overboost_hyst_kPa=self.number(prot["overboost_hyst_kPa"], "protection.overboost_hyst_kPa",
                                           minimum=0.0),
            failsafe_duty=self.number(prot["failsafe_duty"], "protection.failsafe_duty", u_lo, u_hi),
            y_valid_kPa=self.span(prot["y_valid_kPa"], "protection.y_valid_kPa"),
            r_valid_kPa=self.span(prot["r_valid_kPa"], "protection.r_valid_kPa"),
            N_valid_rpm=self.span(prot["N_valid_rpm"], "protection.N_valid_rpm"),
            i_band_kPa=(self.number(pid["i_band_kPa"], "pid.i_band_kPa", above=0.0)
                        if "i_band_kPa" in pid else math.inf),
            notes=notes,
            source=self.source,
        )


def default_calibration_path() -> Path:
    """Return the path of the calibration file shipped with the package."""
    return Path(str(resources.files("ecuboost") / "data" / "default_cal.toml"))


def load_calibration(path=None) -> Calibration:
    """Read and validate a calibration TOML file (default: the shipped one); raise CalibrationError."""
    path = Path(path) if path is not None else default_calibration_path()
    return Calibration.from_dict(read_toml(path, CalibrationError, "calibration file"), str(path))


def write_calibration(cal, path) -> Path:
    """Validate ``cal`` (a Calibration or a mapping in file layout) and write it as TOML to ``path``."""
    path = Path(path)
    data = cal.to_dict() if isinstance(cal, Calibration) else cal
    checked = Calibration.from_dict(data, str(path))
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "wb") as handle:
        tomli_w.dump(checked.to_dict(), handle)
    return path
