"""Progress bars for long reads: tqdm on a terminal, nothing otherwise."""

import sys


def bar(total, description, unit="it"):
    """Return a tqdm bar over ``total`` units, disabled unless stderr is a terminal."""
    from tqdm import tqdm

    return tqdm(total=total, desc=description, unit=unit, unit_scale=True, leave=False,
                disable=not sys.stderr.isatty())
