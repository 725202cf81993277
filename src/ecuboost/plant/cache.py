"""Keep numba's on-disk cache of the plant in step with the sources it was compiled from.

numba checks only the source file of the cached function itself, but the plant's compiled
functions inline code from the other plant modules and the controller's ``tick``. So an index
file older than any plant or controller source is deleted, and numba compiles afresh.
Only the default cache location (``__pycache__`` next to the sources) is looked after.
"""

import os
from pathlib import Path

PLANT_DIR = Path(__file__).resolve().parent
SOURCE_DIRS = (PLANT_DIR, PLANT_DIR.parent / "controller")


def drop_stale_index():
    """Delete the plant's numba cache index files (*.nbi) older than the newest plant or controller source."""
    cache = PLANT_DIR / "__pycache__"
    if os.environ.get("NUMBA_CACHE_DIR") or not cache.is_dir():
        return
    try:
        newest = max(path.stat().st_mtime for folder in SOURCE_DIRS for path in folder.glob("*.py"))
        for index in cache.glob("*.nbi"):
            if index.stat().st_mtime < newest:
                index.unlink()
    except (OSError, ValueError):
        pass
