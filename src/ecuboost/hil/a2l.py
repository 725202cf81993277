"""The A2L (ASAM MCD-2 MC) of the ECU peer's XCP slave: calibration fields as CHARACTERISTICs (float64) at
their packed addresses, controller terms as MEASUREMENTs (float32) on the tick's event channel.
"""

import math
import re

from ecuboost.calibration.rules import Axis, GainRule, Grid, Span
from ecuboost.calibration.spec import FIELDS
from ecuboost.controller import layout
from ecuboost.hil.xcpmemory import CAL_BASE, CAL_ELEMENT, MEAS_BASE, MEAS_ELEMENT, header_index, table_place

UNBOUNDED = 1e12
"""Limit written where the spec sets none (A2L needs both)."""
TERM_LIMITS = {"%": (-1000.0, 1000.0), "%/kPa": (0.0, UNBOUNDED), "-": (-1.0, 255.0)}


def _identifier(text) -> str:
    """Return ``text`` as an A2L identifier (letters, digits, _ . [ ])."""
    return re.sub(r"[^A-Za-z0-9_.\[\]]", "_", text)


def _compu_method(unit) -> str:
    """Return the name of the IDENTICAL conversion of ``unit``."""
    if not unit or unit == "-":
        return "CM_none"
    return "CM_" + re.sub(r"[^A-Za-z0-9]", "_", unit.replace("%", "pct").replace("/", "_per_"))


def _limits(rule, cal) -> tuple:
    """Return (lower, upper) of a Number rule; a bound naming another key takes its value."""
    low, high = -UNBOUNDED, UNBOUNDED
    for op, bound in getattr(rule, "limits", lambda: ())():
        value = bound if isinstance(bound, (int, float)) else _value_of(bound, cal)
        if value is None:
            continue
        if op in (">=", ">"):
            low = max(low, value)
        else:
            high = min(high, value)
    return low, high


def _value_of(key, cal):
    """Return the present numeric value of calibration ``key`` (None if it is not a number)."""
    for field in FIELDS:
        if field.key == key:
            value = getattr(cal, field.attr)
            return value if isinstance(value, float) and math.isfinite(value) else None
    return None


def _address(index) -> str:
    """Return the calibration-memory address of packed index ``index`` as A2L hex."""
    return f"0x{CAL_BASE + CAL_ELEMENT * index:X}"


class _Writer:
    """Collects the A2L blocks of one calibration."""

    def __init__(self, cal):
        self.cal = cal
        self.params = layout.pack(cal)
        self.units = {"", "-"}
        self.blocks = []

    def value(self, name, text, index, unit, limits):
        """Add a VALUE characteristic at packed ``index``."""
        self.units.add(unit)
        self.blocks.append(f'    /begin CHARACTERISTIC {_identifier(name)} "{text}" VALUE {_address(index)} RL_VALUE 0 '
                           f'{_compu_method(unit)} {limits[0]:.17g} {limits[1]:.17g} /end CHARACTERISTIC')

    def axis(self, name, text, *, index, count, unit, limits):
        """Add an AXIS_PTS of ``count`` points from packed ``index``."""
        self.units.add(unit)
        self.blocks.append(f'    /begin AXIS_PTS {_identifier(name)} "{text}" {_address(index)} NO_INPUT_QUANTITY RL_AXIS 0 '
                           f'{_compu_method(unit)} {count} {limits[0]:.17g} {limits[1]:.17g} /end AXIS_PTS')

    def table(self, kind, name, text, *, index, unit, limits, axes):
        """Add a CURVE or MAP at packed ``index`` on ``axes`` [(name, unit, count, limits)]."""
        self.units.add(unit)
        described = "\n".join(
            f"      /begin AXIS_DESCR COM_AXIS NO_INPUT_QUANTITY {_compu_method(u)} {n} {lo:.17g} {hi:.17g} "
            f"AXIS_PTS_REF {_identifier(a)} /end AXIS_DESCR" for a, u, n, (lo, hi) in axes)
        self.blocks.append(f'    /begin CHARACTERISTIC {_identifier(name)} "{text}" {kind} {_address(index)} RL_VALUE 0 '
                           f'{_compu_method(unit)} {limits[0]:.17g} {limits[1]:.17g}\n{described}\n'
                           f'    /end CHARACTERISTIC')

    def field(self, field):
        """Add the characteristics of one packed calibration field."""
        rule, value = field.rule, getattr(self.cal, field.attr)
        if not field.is_table:
            limits = _limits(rule, self.cal) if not isinstance(rule, Span) else (-UNBOUNDED, UNBOUNDED)
            names = [field.key] if len(field.packed) == 1 else [f"{field.key}[{i}]" for i in range(len(field.packed))]
            for name, slot in zip(names, field.packed):
                self.value(name, field.comment, header_index(slot), field.unit, limits)
            return
        offset, length = table_place(self.params, field)
        if isinstance(rule, GainRule):
            gain_limits = (0.0, UNBOUNDED)
            if value.is_scalar:
                self.value(field.key, field.comment, offset + 1, field.unit, gain_limits)
                return
            axis = f"{field.key}.N"
            self.axis(axis, "engine speed axis", index=offset, count=length, unit="rpm", limits=(0.0, UNBOUNDED))
            self.table("CURVE", field.key, field.comment, index=offset + length, unit=field.unit, limits=gain_limits,
                       axes=[(axis, "rpm", length, (0.0, UNBOUNDED))])
        elif isinstance(rule, Axis):
            self.axis(field.key, field.comment, index=offset, count=length, unit=field.unit,
                      limits=(-UNBOUNDED, UNBOUNDED))
        elif isinstance(rule, Grid):
            by_key = {f.key: f for f in FIELDS}
            x, y = by_key[rule.columns], by_key[rule.rows]
            axes = [(x.key, x.unit, len(getattr(self.cal, x.attr)), (-UNBOUNDED, UNBOUNDED)),
                    (y.key, y.unit, len(getattr(self.cal, y.attr)), (-UNBOUNDED, UNBOUNDED))]
            self.table("MAP", field.key, field.comment, index=offset, unit=field.unit,
                       limits=_limits(rule.cell, self.cal), axes=axes)

    def measurements(self):
        """Add one MEASUREMENT per controller term."""
        for k, (_, term, unit, meaning) in enumerate(layout.OUTPUT_SLOTS):
            self.units.add(unit)
            low, high = TERM_LIMITS.get(unit, (-UNBOUNDED, UNBOUNDED))
            self.blocks.append(f'    /begin MEASUREMENT {_identifier(term)} "{meaning}" FLOAT32_IEEE {_compu_method(unit)} '
                               f'0 0 {low:.17g} {high:.17g} ECU_ADDRESS 0x{MEAS_BASE + MEAS_ELEMENT * k:X} '
                               f'/end MEASUREMENT')


def a2l_text(cal, master_id, slave_id, event_name="tick") -> str:
    """Return the A2L of the XCP slave for ``cal`` on CAN IDs ``master_id`` / ``slave_id``."""
    writer = _Writer(cal)
    for field in FIELDS:
        if field.packed:
            writer.field(field)
    writer.measurements()
    cycle_ms = max(1, round(cal.Ts * 1000))
    methods = "\n".join(f'    /begin COMPU_METHOD {_compu_method(u)} "" IDENTICAL "%.6g" "{u if u != "-" else ""}" '
                        f'/end COMPU_METHOD' for u in sorted(writer.units))
    size = CAL_ELEMENT * writer.params.size
    return f"""ASAP2_VERSION 1 71
/begin PROJECT ecuboost "ecuboost boost-pressure ECU"
  /begin HEADER "written by ecuboost a2l" VERSION "layout {layout.LAYOUT_ID:.0f}" /end HEADER
  /begin MODULE ecuboost_ecu "boost controller: feedforward map plus discrete PID"
    /begin MOD_COMMON "" BYTE_ORDER MSB_LAST ALIGNMENT_BYTE 1 ALIGNMENT_WORD 1 ALIGNMENT_LONG 1 ALIGNMENT_FLOAT32_IEEE 1 ALIGNMENT_FLOAT64_IEEE 1 /end MOD_COMMON
    /begin MOD_PAR "ecuboost ECU peer"
      /begin MEMORY_SEGMENT calibration "packed controller parameters" DATA RAM INTERN 0x{CAL_BASE:X} 0x{size:X} -1 -1 -1 -1 -1 /end MEMORY_SEGMENT
      /begin MEMORY_SEGMENT terms "terms of the last tick" VARIABLES RAM INTERN 0x{MEAS_BASE:X} 0x{MEAS_ELEMENT * len(layout.OUTPUT_SLOTS):X} -1 -1 -1 -1 -1 /end MEMORY_SEGMENT
    /end MOD_PAR
    /begin IF_DATA XCP
      /begin PROTOCOL_LAYER 0x0100 1000 1000 0 0 0 0 0 8 8 BYTE_ORDER_MSB_LAST ADDRESS_GRANULARITY_BYTE
        OPTIONAL_CMD GET_COMM_MODE_INFO OPTIONAL_CMD GET_ID OPTIONAL_CMD SET_MTA OPTIONAL_CMD UPLOAD
        OPTIONAL_CMD SHORT_UPLOAD OPTIONAL_CMD DOWNLOAD OPTIONAL_CMD DOWNLOAD_NEXT
        OPTIONAL_CMD GET_DAQ_PROCESSOR_INFO OPTIONAL_CMD GET_DAQ_RESOLUTION_INFO OPTIONAL_CMD GET_DAQ_EVENT_INFO
        OPTIONAL_CMD FREE_DAQ OPTIONAL_CMD ALLOC_DAQ OPTIONAL_CMD ALLOC_ODT OPTIONAL_CMD ALLOC_ODT_ENTRY
      /end PROTOCOL_LAYER
      /begin DAQ DYNAMIC 0 1 0 OPTIMISATION_TYPE_DEFAULT ADDRESS_EXTENSION_FREE IDENTIFICATION_FIELD_TYPE_ABSOLUTE
        GRANULARITY_ODT_ENTRY_SIZE_DAQ_BYTE 7 OVERLOAD_INDICATION_PID
        /begin EVENT "{event_name}" "{event_name}" 0 DAQ 1 {cycle_ms} 6 0 /end EVENT
      /end DAQ
      /begin XCP_ON_CAN 0x0100 CAN_ID_MASTER 0x{master_id:X} CAN_ID_SLAVE 0x{slave_id:X} BAUDRATE 500000 /end XCP_ON_CAN
    /end IF_DATA
{methods}
    /begin RECORD_LAYOUT RL_VALUE FNC_VALUES 1 FLOAT64_IEEE ROW_DIR DIRECT /end RECORD_LAYOUT
    /begin RECORD_LAYOUT RL_AXIS AXIS_PTS_X 1 FLOAT64_IEEE INDEX_INCR DIRECT /end RECORD_LAYOUT
{chr(10).join(writer.blocks)}
  /end MODULE
/end PROJECT
"""
