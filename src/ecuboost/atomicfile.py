"""Atomic output files: written under a temporary name beside the target, renamed into place when complete.

Every writer (CSV, JSON, TOML, bus logs, plots, reports) goes through :func:`atomic_path`, so a
failure (full disk, read-only or missing directory, an interrupt) leaves the previous file or
nothing, never a partial one; an OSError becomes one OutputError naming the file.
"""

import contextlib
import os
import tempfile
from pathlib import Path

from ecuboost.errors import OutputError


def _reason(exc) -> str:
    """Return the plain reason of an OSError ('Permission denied', 'File too large', ...)."""
    return exc.strerror or str(exc)


def output_dir(path) -> Path:
    """Create directory ``path`` with its parents if needed and return it; raise OutputError naming it."""
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise OutputError(f"{path}: cannot write into it: exists and is not a directory") from None
    except OSError as exc:
        raise OutputError(f"{path}: cannot create directory: {_reason(exc)}") from None
    return path


def _umask() -> int:
    """Return the process umask (read by setting and restoring it)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary path beside ``path`` (same suffix); rename it to ``path`` if the block succeeds, else remove it."""
    path = Path(path)
    output_dir(path.parent)
    try:
        handle, temporary = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix or ".tmp", dir=path.parent)
        os.close(handle)
        os.chmod(temporary, 0o666 & ~_umask())
    except OSError as exc:
        raise OutputError(f"{path}: cannot write: {_reason(exc)}") from None
    temporary = Path(temporary)
    try:
        yield temporary
        os.replace(temporary, path)
    except OSError as exc:
        raise OutputError(f"{path}: cannot write: {_reason(exc)}") from None
    finally:
        temporary.unlink(missing_ok=True)


def write_bytes(path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; return the path."""
    with atomic_path(path) as temporary:
        temporary.write_bytes(data)
    return Path(path)


def write_text(path, text: str) -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically; return the path."""
    return write_bytes(path, text.encode("utf-8"))


def save_figure(figure, path, dpi=100) -> Path:
    """Save a matplotlib ``figure`` as an image at ``path`` (format from the suffix) atomically; return the path."""
    with atomic_path(path) as temporary:
        figure.savefig(temporary, dpi=dpi)
    return Path(path)
