"""The log readers by kind, registered by name as in python-can: each a ``module:function`` imported only when its
format is read, all called the one way, :func:`read`.

A reader takes ``(path, data)`` (the file's path and bytes) and returns a RawLog; the keywords it
also wants of the read (``dbc``, ``signals``: a bus log's signal map; ``kind``: the detected kind)
are named when it is registered.
"""

import importlib
from dataclasses import dataclass

from ecuboost.errors import DataFormatError


@dataclass(frozen=True)
class Reader:
    """The reader of one log kind: ``target`` "module:function", and the read's keywords it takes (``options``)."""

    target: str
    options: tuple = ()

    def function(self):
        """The reader function, its module imported now."""
        module, name = self.target.split(":")
        return getattr(importlib.import_module(module), name)


READERS = {}
"""Log kind -> its Reader."""


def register(kind, target, options=()) -> None:
    """Register ``target`` ("module:function") as the reader of log ``kind``, taking the keywords ``options``."""
    READERS[kind] = Reader(target, tuple(options))


def read(kind, path, data, **context):
    """Read ``data`` of the log at ``path`` with the reader of ``kind``; ``context``: dbc, signals (bus logs)."""
    if kind not in READERS:
        raise DataFormatError(f"{path}: no reader for logs of kind {kind!r} (known: {', '.join(READERS)})")
    reader = READERS[kind]
    context = {**context, "kind": kind}
    return reader.function()(path, data, **{name: context[name] for name in reader.options})


for _kind, _target in (("schema", "schema:read_schema"), ("mhd", "mhd:read_mhd"),
                       ("delimited", "delimited:read_delimited"), ("msl", "msl:read_msl"), ("mlg", "mlg:read_mlg"),
                       ("mdf", "mdf:read_mdf"), ("mat5", "matfile:read_mat5"), ("mat73", "matfile:read_mat73")):
    register(_kind, "ecuboost.logs." + _target)
for _kind in ("blf", "asc", "mf4"):
    register(_kind, "ecuboost.logs.canlog:read_canlog", ("dbc", "signals", "kind"))
