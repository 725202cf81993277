"""The project's measured-data CSV (``ecuboost.measured``) as a log."""

from ecuboost.logs.rawlog import Channel, RawLog, constant
from ecuboost.measured import SCHEMA_UNITS, read_measured


def read_schema(path, data):
    """RawLog of a schema CSV: its columns, schema units implied."""
    measured = read_measured(path)
    raw = RawLog(str(path), "schema", "ecuboost schema CSV", {}, time_channel="t", header="line 1",
                 row_name=lambda i: f"line {i + 2}")
    for name, values in measured.columns.items():
        raw.add(Channel(name, SCHEMA_UNITS.get(name, ""), constant(values), unit_implied=True))
    return raw
