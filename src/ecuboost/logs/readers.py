"""Log readers registered by kind, imported on use, all called through :func:`read`.

A reader takes ``(path, data)`` and returns a RawLog; extra keywords are named at registration.
"""

import importlib
from dataclasses import dataclass

from ecuboost.errors import DataFormatError


@dataclass(frozen=True)
class Reader:
    """Reader of one kind: ``target`` "module:function" and its keywords ``options``."""

    target: str
    options: tuple = ()

    def function(self):
        """The reader function, imported now."""
        module, name = self.target.split(":")
        return getattr(importlib.import_module(module), name)


READERS = {}
"""Log kind -> its Reader."""


def register(kind, target, options=()) -> None:
    """Register ``target`` as the reader of ``kind`` taking ``options``."""
    READERS[kind] = Reader(target, tuple(options))


def read(kind, path, data, **context):
    """Read ``data`` of ``path`` with the reader of ``kind``; ``context``: dbc, signals."""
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
