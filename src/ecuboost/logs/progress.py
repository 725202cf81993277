"""Progress bars for long reads: tqdm on a terminal only."""

import sys


def bar(items, description, unit="it"):
    """``items`` (sized) in a tqdm bar shown when stderr is a terminal."""
    from tqdm import tqdm

    return tqdm(items, total=len(items), desc=description, unit=unit, unit_scale=True, leave=False,
                disable=not sys.stderr.isatty())
