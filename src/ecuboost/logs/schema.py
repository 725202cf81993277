"""The project's own measured-data CSV (``ecuboost.measured``) as a log: channels named and unitted like the schema."""

from ecuboost.logs.rawlog import Channel, RawLog, constant
from ecuboost.measured import SCHEMA_UNITS, read_measured


def read_schema(path, data):
    """Read a schema CSV into a RawLog whose channels are its columns (schema units, implied, not written; extras without)."""
    measured = read_measured(path)
    raw = RawLog(str(path), "schema", "ecuboost schema CSV", {}, time_channel="t", header="line 1",
                 row_name=lambda i: f"line {i + 2}")
    for name, values in measured.columns.items():
        raw.add(Channel(name, SCHEMA_UNITS.get(name, ""), constant(values), unit_implied=True))
    return raw
