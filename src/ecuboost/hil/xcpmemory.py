"""The ECU peer's XCP memory: packed calibration (float64 at CAL_BASE + 8 i), last tick's terms (float32 at
MEAS_BASE + 4 k), texts at TEXT_BASE; only the A2L's characteristics are writable, and :func:`unpack`
refuses a vector whose header changed or that does not re-pack to itself.
"""

import numpy as np

from ecuboost.calibration import Calibration
from ecuboost.calibration.rules import Flag, GainRule, Grid
from ecuboost.calibration.spec import FIELDS
from ecuboost.controller import layout
from ecuboost.errors import CalibrationError
from ecuboost.hil.xcpaddress import ERR_OUT_OF_RANGE, Region, XcpMemory, XcpRefused

CAL_BASE = 0x0001_0000
MEAS_BASE = 0x0002_0000
TEXT_BASE = 0x0003_0000
CAL_ELEMENT = 8
MEAS_ELEMENT = 4


def header_index(name) -> int:
    """Return the header slot of packed name ``name`` (P_<name>)."""
    return layout.HEADER_NAMES.index(name)


def table_place(params, field) -> tuple:
    """Return (offset, length) of table ``field`` in the packed vector ``params``."""
    name = field.packed[0]
    return int(params[header_index(f"{name}_OFF")]), int(params[header_index(f"{name}_LEN")])


def characteristic_elements(params) -> frozenset:
    """Return the packed indices the A2L declares as characteristics."""
    indices = {header_index(name) for f in layout.SCALAR_FIELDS for name in f.packed}
    for field in layout.TABLE_FIELDS:
        offset, length = table_place(params, field)
        if isinstance(field.rule, GainRule):
            indices.update([offset + 1] if length == 1 else range(offset, offset + 2 * length))
        else:
            indices.update(range(offset, offset + length))
    return frozenset(indices)


SCALAR_SLOTS = sum(len(f.packed) for f in layout.SCALAR_FIELDS)
"""Header slots holding scalar values; the table offsets, lengths and the layout marker follow them."""


def _table_header(params) -> np.ndarray:
    """Return the header slots of ``params`` that locate the tables, and the layout marker."""
    return np.asarray(params[SCALAR_SLOTS:len(layout.HEADER_NAMES)])


def _read_field(params, field, current):
    """Return the TOML value of ``field`` read back from ``params``; ``current``: its present value."""
    rule = field.rule
    if not field.is_table:
        values = [float(params[header_index(name)]) for name in field.packed]
        if isinstance(rule, Flag):
            return values[0] != 0.0
        return values if isinstance(rule.to_toml(current), list) else values[0]
    offset, length = table_place(params, field)
    cells = [float(v) for v in params[offset:offset + len(rule.pack(current))]]
    if isinstance(rule, GainRule):
        return cells[1] if current.is_scalar else {"N": cells[:length], "value": cells[length:]}
    if isinstance(rule, Grid):
        columns = len(rule.to_toml(current)[0])
        return [cells[i:i + columns] for i in range(0, length, columns)]
    return cells


def unpack(params, like, source="XCP") -> "Calibration":
    """Return the Calibration packed as ``params`` (shaped like ``like``'s); CalibrationError if none."""
    if not np.array_equal(_table_header(params), _table_header(layout.pack(like))):
        raise CalibrationError(f"{source}: the table offsets, lengths and layout marker are not writable")
    doc = like.to_dict()
    for field in FIELDS:
        if not field.packed:
            continue
        table = doc.setdefault(field.section, {}) if field.section else doc
        value = _read_field(params, field, getattr(like, field.attr))
        if field.required or value != field.rule.to_toml(like.default_of(field)):
            table[field.name] = value
        else:
            table.pop(field.name, None)  # at its default (e.g. no integrator band): left out, as in a file
    cal = Calibration.from_dict(doc, source)
    if not np.array_equal(layout.pack(cal), params):
        raise CalibrationError(f"{source}: the written memory is no packed calibration (offsets, lengths or "
                               f"the layout marker changed, or an axis of a scalar gain)")
    return cal


def _bytes(array, offset, n) -> bytes:
    """Return ``n`` bytes from ``offset`` of ``array`` in Intel byte order."""
    return array.tobytes()[offset:offset + n]


class EcuMemory:
    """The XCP address space of one controller: calibration, terms (float32), texts."""

    def __init__(self, controller, on_change, texts):
        """``on_change(cal)`` gets each validated calibration; ``texts`` go from TEXT_BASE."""
        self.controller = controller
        self.on_change = on_change
        self.terms = np.zeros(len(layout.OUTPUT_SLOTS), dtype="<f4")
        self.text_places, blob = [], b""
        for text in texts:
            data = text.encode("ascii")
            self.text_places.append((TEXT_BASE + len(blob), len(data)))
            blob += data
        params = controller.params
        self.memory = XcpMemory(
            [Region("terms", MEAS_BASE, self.terms.nbytes, lambda o, n: _bytes(self.terms, o, n)),
             Region("texts", TEXT_BASE, len(blob), lambda o, n: blob[o:o + n])],
            Region("calibration", CAL_BASE, params.nbytes, lambda o, n: _bytes(self.controller.params, o, n),
                   element=CAL_ELEMENT, writable=characteristic_elements(params)),
            self._commit)

    def sample(self) -> None:
        """Copy the last tick's terms into the measurement area (call after each tick)."""
        with np.errstate(over="ignore"):  # a term beyond float32 is inf in the mirror, as it would be in the ECU
            self.terms[:] = self.controller.out

    def _commit(self, image) -> None:
        """Validate a written calibration image like a file; apply it or refuse it."""
        params = np.frombuffer(image, dtype="<f8").astype(np.float64)
        try:
            cal = unpack(params, self.controller.cal)
        except CalibrationError as exc:
            raise XcpRefused(ERR_OUT_OF_RANGE, str(exc)) from None
        if cal.Ts != self.controller.cal.Ts:
            raise XcpRefused(ERR_OUT_OF_RANGE, "Ts cannot change while the ECU runs on its tick")
        self.controller.params[:] = params
        self.controller.cal = cal
        self.on_change(cal)
