"""The latest results of a whole-record evaluation, keyed by scalars and array identity (arrays held), read-only."""

from collections import OrderedDict

import numpy as np


class Memo:
    """The ``size`` latest results of one evaluation."""

    def __init__(self, size):
        """An empty memo of ``size``."""
        self.size = size
        self.entries = OrderedDict()

    def get(self, evaluate, arrays, scalars):
        """``evaluate()`` for ``arrays`` (by identity) and ``scalars``, from the memo when held."""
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
    """Hashable key of numpy tables."""
    return tuple((t.shape, t.tobytes()) for t in map(np.asarray, tables))
