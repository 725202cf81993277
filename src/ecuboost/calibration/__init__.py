"""Calibration TOML files to a frozen validated :class:`Calibration` and back, per ``spec``."""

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
    """Methods of :class:`Calibration`."""

    @classmethod
    def from_dict(cls, d, source="<dict>"):
        """Validated Calibration of mapping ``d``; CalibrationError names ``source``."""
        return _Reader(source, d).calibration()

    def updated(self, changes, source=None):
        """Validated copy with ``changes`` (file layout) merged in."""
        return Calibration.from_dict(_merged(self.to_dict(), changes), self.source if source is None else source)

    def default_of(self, field):
        """Value of ``field`` when left out (None if required)."""
        if field.required:
            return None
        if isinstance(field.default, SameAs):
            return getattr(self, _BY_KEY[field.default.key].attr)
        return field.default

    def to_dict(self) -> dict:
        """TOML-ready mapping, keys at default left out."""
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
    """``base`` with ``changes``: sections merged key by key, others replaced."""
    merged = dict(base)
    for key, value in changes.items():
        if key in _SECTION_NAMES and isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = {**merged[key], **value}
        else:
            merged[key] = value
    return merged


class _Reader(Reader):
    """Checks one mapping against the spec."""

    def __init__(self, source, d):
        super().__init__(source)
        self.d = d
        self.values = {}

    def structure(self):
        """Check section and key names."""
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
        """Checked value of ``key`` (default if absent), referenced fields first."""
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
        """Validated Calibration of the mapping."""
        self.structure()
        if self.value("integral.enabled") and any(map(math.isfinite, self.value("pid.i_band_kPa").value)):
            self.fail("pid.i_band_kPa", "must be absent with integral.enabled = true (the integral has no band)")
        return Calibration(**{f.attr: self.value(f.key) for f in FIELDS}, source=self.source)


def default_calibration_path() -> Path:
    """Path of the shipped calibration."""
    return Path(str(resources.files("ecuboost") / "data" / "default_cal.toml"))


def load_calibration(path=None) -> Calibration:
    """Validated calibration of a TOML file (default shipped); CalibrationError."""
    path = Path(path) if path is not None else default_calibration_path()
    return Calibration.from_dict(read_toml(path, CalibrationError, "calibration file"), str(path))


def write_calibration(cal, path, header=()) -> Path:
    """Validate ``cal`` and write it as commented TOML to ``path``."""
    path = Path(path)
    data = cal.to_dict() if isinstance(cal, _Calibration) else cal
    doc = Calibration.from_dict(data, str(path)).to_dict()
    text = toml_text(doc, COMMENTS, header)
    if Calibration.from_dict(tomllib.loads(text), str(path)).to_dict() != doc:
        raise CalibrationError(f"{path}: the calibration would not read back as written")
    return write_bytes(path, text.encode())
