"""Controller calibration files: TOML in, validated frozen :class:`Calibration` out, and back.

One file per calibration, laid out as ``ecuboost.calibration.spec`` states it (sections
``[pid]``, ``[gain_schedule]``, ``[feedforward]``, optional ``[feedforward_adaptation]``,
``[protection]``; units, rules and defaults per key there and in docs/controller.md). Reader,
writer and the controller's packing all follow that one spec.
"""

import dataclasses
import math
import tomllib
from importlib import resources
from pathlib import Path

from ecuboost.calibration.rules import Gain, Reader
from ecuboost.calibration.spec import FIELDS, SECTIONS, SameAs
from ecuboost.errors import CalibrationError
from ecuboost.atomicfile import write_bytes
from ecuboost.tomlfile import read_toml, toml_text

__all__ = ["COMMENTS", "Calibration", "Gain", "load_calibration", "write_calibration", "default_calibration_path"]

_BY_KEY = {f.key: f for f in FIELDS}
_SECTION_NAMES = tuple(s.name for s in SECTIONS)
COMMENTS = {**{s.name: s.comment for s in SECTIONS},
            **{f.key: f"{f.comment} [{f.unit}]" if f.unit else f.comment for f in FIELDS}}
"""Comment written above each section and key of a calibration file."""


class _Calibration:
    """Methods of :class:`Calibration` (its attributes are the spec's fields plus ``source``)."""

    @classmethod
    def from_dict(cls, d, source="<dict>"):
        """Validate a parsed calibration mapping; raise CalibrationError naming ``source`` and the key."""
        return _Reader(source, d).calibration()

    def updated(self, changes, source=None):
        """Return a validated copy with ``changes`` (file layout, e.g. {"pid": {"Kp": 2.0}}) merged in."""
        return Calibration.from_dict(_merged(self.to_dict(), changes), self.source if source is None else source)

    def default_of(self, field):
        """Return the value ``field`` takes when a file leaves it out (None for a required field)."""
        if field.required:
            return None
        if isinstance(field.default, SameAs):
            return getattr(self, _BY_KEY[field.default.key].attr)
        return field.default

    def to_dict(self) -> dict:
        """Return the calibration as a TOML-ready mapping (the file layout; keys at their default left out)."""
        doc = {}
        for field in FIELDS:
            value = getattr(self, field.attr)
            if not field.required and value == self.default_of(field):
                continue
            table = doc.setdefault(field.section, {}) if field.section else doc
            table[field.name] = field.rule.to_toml(value)
        return doc


Calibration = dataclasses.make_dataclass(
    "Calibration",
    [(f.attr, object) for f in FIELDS] + [("source", str, dataclasses.field(default="<dict>"))],
    bases=(_Calibration,), frozen=True, kw_only=True,
)
Calibration.__module__ = __name__
Calibration.__doc__ = "A validated controller calibration: one attribute per spec field (units there), and ``source``."


def _merged(base, changes):
    """Return ``base`` with ``changes`` merged in: sections ([pid], ...) key by key, other values replaced."""
    merged = dict(base)
    for key, value in changes.items():
        if key in _SECTION_NAMES and isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = {**merged[key], **value}
        else:
            merged[key] = value
    return merged


class _Reader(Reader):
    """Checks one calibration mapping against the spec; every error names the file and the dotted key."""

    def __init__(self, source, d):
        super().__init__(source)
        self.d = d
        self.values = {}

    def structure(self):
        """Check the sections and key names of the mapping (values are checked by ``value``)."""
        top = [f for f in FIELDS if not f.section]
        self.keys(self.d, "",
                  tuple(f.name for f in top if f.required) + tuple(s.name for s in SECTIONS if not s.optional),
                  tuple(f.name for f in top if not f.required) + tuple(s.name for s in SECTIONS if s.optional))
        for section in SECTIONS:
            if section.name in self.d:
                fields = [f for f in FIELDS if f.section == section.name]
                self.keys(self.d[section.name], section.name + ".", tuple(f.name for f in fields if f.required),
                          tuple(f.name for f in fields if not f.required))

    def value(self, key):
        """Return the checked value of field ``key`` (its default if absent), reading the fields it refers to first."""
        if key not in self.values:
            field = _BY_KEY[key]
            table = self.d.get(field.section, {}) if field.section else self.d
            if field.name in table:
                self.values[key] = field.rule.read(table[field.name], key, self)
            elif isinstance(field.default, SameAs):
                self.values[key] = self.value(field.default.key)
            else:
                self.values[key] = field.default
        return self.values[key]

    def calibration(self):
        """Return the validated Calibration of the mapping."""
        self.structure()
        if self.value("integral.enabled") and any(map(math.isfinite, self.value("pid.i_band_kPa").value)):
            self.fail("pid.i_band_kPa", "must be absent with integral.enabled = true (the integral has no band)")
        return Calibration(**{f.attr: self.value(f.key) for f in FIELDS}, source=self.source)


def default_calibration_path() -> Path:
    """Return the path of the calibration file shipped with the package."""
    return Path(str(resources.files("ecuboost") / "data" / "default_cal.toml"))


def load_calibration(path=None) -> Calibration:
    """Read and validate a calibration TOML file (default: the shipped one); raise CalibrationError."""
    path = Path(path) if path is not None else default_calibration_path()
    return Calibration.from_dict(read_toml(path, CalibrationError, "calibration file"), str(path))


def write_calibration(cal, path, header=()) -> Path:
    """Validate ``cal`` (a Calibration or a mapping in file layout), write it as commented TOML to ``path``."""
    path = Path(path)
    data = cal.to_dict() if isinstance(cal, _Calibration) else cal
    doc = Calibration.from_dict(data, str(path)).to_dict()
    text = toml_text(doc, COMMENTS, header)
    if Calibration.from_dict(tomllib.loads(text), str(path)).to_dict() != doc:
        raise CalibrationError(f"{path}: the calibration would not read back as written")
    return write_bytes(path, text.encode())
