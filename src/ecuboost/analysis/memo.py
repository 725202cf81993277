"""The latest results of a whole-record evaluation, reused while its inputs are the same.

An effect's search changes one parameter at a time: a sensor term leaves the actuator series as they
were, a delay leaves the map's pressure, a dynamics fit leaves the static position. A :class:`Memo`
keys one evaluation by its scalar arguments and by the identity of its array arguments (it holds
those arrays, so an identity cannot be reused by a new array while the entry lives). Results are
returned read-only: every caller gets the same array.
"""

from collections import OrderedDict

import numpy as np


class Memo:
    """The ``size`` latest results of one evaluation, keyed by (arrays by identity, hashable scalars)."""

    def __init__(self, size):
        """An empty memo keeping ``size`` results."""
        self.size = size
        self.entries = OrderedDict()

    def get(self, evaluate, arrays, scalars):
        """``evaluate()`` for the input ``arrays`` (by identity) and ``scalars`` (hashable), from the memo when held."""
        key = (tuple(id(a) for a in arrays), scalars)
        held = self.entries.get(key)
        if held is not None and all(a is b for a, b in zip(held[0], arrays)):
            self.entries.move_to_end(key)
            return held[1]
        value = evaluate()
        if isinstance(value, np.ndarray) and not any(value is a for a in arrays):
            value.flags.writeable = False
        self.entries[key] = (tuple(arrays), value)
        while len(self.entries) > self.size:
            self.entries.popitem(last=False)
        return value

    def clear(self):
        """Forget every result."""
        self.entries.clear()


def table_key(*tables):
    """Hashable key of numpy tables (their shapes and bytes)."""
    return tuple((t.shape, t.tobytes()) for t in map(np.asarray, tables))
