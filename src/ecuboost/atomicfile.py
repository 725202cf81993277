"""Atomic output files: written under a temporary name beside the target, renamed into place when complete.

Every writer (CSV, JSON, TOML, bus logs, plots, reports) goes through :func:`atomic_path`, so a
failure (full disk, read-only or missing directory, an interrupt) leaves the previous file or
nothing, never a partial one; an OSError becomes one OutputError naming the file.
"""

import contextlib
import os
import tempfile
from pathlib import Path

from ecuboost.errors import OutputError, raise_if_received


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


def _existing_ancestor(path) -> Path:
    """The nearest of ``path``'s ancestors (``path`` itself excluded) that exists."""
    for ancestor in Path(path).absolute().parents:
        if ancestor.exists():
            return ancestor
    return Path("/")


def _probe(path, directory):
    """Raise OutputError if file (or, with ``directory``, directory) ``path`` could not be created; leave nothing."""
    path = Path(path)
    if path.is_dir() and not directory:
        raise OutputError(f"{path}: cannot write: is a directory")
    if path.exists() and not path.is_dir() and directory:
        raise OutputError(f"{path}: cannot write into it: exists and is not a directory")
    where = path if directory and path.is_dir() else path.parent
    ancestor = where if where.exists() else _existing_ancestor(where)
    if not ancestor.is_dir():
        raise OutputError(f"{path}: cannot write: {ancestor} is not a directory")
    try:
        if ancestor == where:
            handle, trial = tempfile.mkstemp(prefix=".ecuboost-probe.", dir=where)
            os.close(handle)
            os.unlink(trial)
        else:
            os.rmdir(tempfile.mkdtemp(prefix=".ecuboost-probe.", dir=ancestor))
    except OSError as exc:
        action = "cannot write" if ancestor == where else "cannot create directory"
        raise OutputError(f"{path if ancestor == where and not directory else where}: {action}: {_reason(exc)}") from None


def check_writable(*files, directories=()) -> None:
    """Before any work: raise OutputError naming the first of ``files`` or ``directories`` (None skipped) that could
    not be written (the directory missing, read-only, under a regular file, ...); create nothing."""
    for path in files:
        if path is not None:
            _probe(path, directory=False)
    for path in directories:
        if path is not None:
            _probe(path, directory=True)


def _umask() -> int:
    """Return the process umask (read by setting and restoring it)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary path beside ``path`` (same suffix); rename it to ``path`` if the block succeeds and no signal
    ended the command meanwhile, else remove it."""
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
        raise_if_received()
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
