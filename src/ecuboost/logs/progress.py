"""Progress bars for long reads: tqdm on a terminal, nothing otherwise."""

import sys


def bar(items, description, unit="it"):
    """Return ``items`` (a sized iterable) wrapped in a tqdm bar, shown only when stderr is a terminal."""
    from tqdm import tqdm

    return tqdm(items, total=len(items), desc=description, unit=unit, unit_scale=True, leave=False,
                disable=not sys.stderr.isatty())
