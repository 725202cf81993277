"""Atomic output files: temporary name beside the target, renamed when complete.

Inside :func:`output_set` (one per command) a failing command takes back all it wrote.
"""

import contextlib
import os
import shutil
import stat
import tempfile
from pathlib import Path

from ecuboost.errors import Interrupted, OutputError, raise_if_received

_SETS = []
"""The open output sets, innermost last."""


class _OutputSet:
    """Files one command placed (path -> backup or None) and directories it created."""

    def __init__(self):
        self.placed = {}
        self.created = []

    def place(self, temporary, path) -> None:
        """Move ``temporary`` to ``path``, backing up the replaced file the first time."""
        if path not in self.placed:
            backup = None
            if path.is_file():
                backup = path.with_name(f".{path.name}.ecuboost-previous")
                backup.unlink(missing_ok=True)
                try:
                    os.link(path, backup)
                except OSError:  # no hard links here: a copy
                    shutil.copy2(path, backup)
            self.placed[path] = backup
        os.replace(temporary, path)

    def keep(self) -> None:
        """Keep every file; drop the backups."""
        for backup in self.placed.values():
            if backup is not None:
                backup.unlink(missing_ok=True)

    def take_back(self) -> None:
        """Restore replaced files, remove new ones and created empty directories."""
        for path, backup in reversed(list(self.placed.items())):
            with contextlib.suppress(OSError):
                if backup is not None:
                    os.replace(backup, path)
                else:
                    path.unlink(missing_ok=True)
        for directory in reversed(self.created):
            with contextlib.suppress(OSError):
                directory.rmdir()


@contextlib.contextmanager
def output_set(keep_on_interrupt=False):
    """Files written inside kept if the block ends normally (or by a signal, ``keep_on_interrupt``), else taken back."""
    current = _OutputSet()
    _SETS.append(current)
    try:
        yield current
    except Interrupted:
        current.keep() if keep_on_interrupt else current.take_back()
        raise
    except BaseException:
        current.take_back()
        raise
    else:
        current.keep()
    finally:
        _SETS.remove(current)


def _reason(exc) -> str:
    """Plain reason of an OSError."""
    return exc.strerror or str(exc)


def output_dir(path) -> Path:
    """Create directory ``path`` with parents; OutputError naming it."""
    path = Path(path)
    absolute = path.absolute()
    missing = [p for p in (absolute, *absolute.parents) if not p.exists()]
    try:
        path.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise OutputError(f"{path}: cannot write into it: exists and is not a directory") from None
    except OSError as exc:
        raise OutputError(f"{path}: cannot create directory: {_reason(exc)}") from None
    if _SETS:
        _SETS[-1].created.extend(reversed(missing))
    return path


def _existing_ancestor(path) -> Path:
    """Nearest existing ancestor of ``path``."""
    for ancestor in Path(path).absolute().parents:
        if ancestor.exists():
            return ancestor
    return Path("/")


def _probe(path, directory):
    """OutputError if ``path`` (file or ``directory``) could not be created."""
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


def _same_file(a, b) -> bool:
    """Whether ``a`` and ``b`` name one file."""
    try:
        return os.path.samefile(a, b)
    except OSError:
        return Path(a).absolute() == Path(b).absolute()


def _check_target(path, inputs) -> None:
    """OutputError if ``path`` is a special file or one of ``inputs``."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        mode = None
    if mode is not None and not (stat.S_ISREG(mode) or stat.S_ISDIR(mode)):
        raise OutputError(f"{path}: cannot write: not a regular file (a FIFO, device or socket)")
    for source in inputs:
        if source is not None and _same_file(path, source):
            raise OutputError(f"{path}: is also an input of this command; write the output elsewhere")


def check_writable(*files, directories=(), inputs=()) -> None:
    """Before any work: OutputError naming the first unwritable of ``files``, ``directories``; creates nothing."""
    for path in files:
        if path is not None:
            _check_target(path, inputs)
            _probe(path, directory=False)
    for path in directories:
        if path is not None:
            _probe(path, directory=True)


def _umask() -> int:
    """The process umask."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_path(path):
    """Temporary path beside ``path``, renamed onto it if the block succeeds unsignalled."""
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
        if _SETS:
            _SETS[-1].place(temporary, path)
        else:
            os.replace(temporary, path)
    except OSError as exc:
        raise OutputError(f"{path}: cannot write: {_reason(exc)}") from None
    finally:
        temporary.unlink(missing_ok=True)


def write_bytes(path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; the path."""
    with atomic_path(path) as temporary:
        temporary.write_bytes(data)
    return Path(path)


def write_text(path, text: str) -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically; the path."""
    return write_bytes(path, text.encode("utf-8"))


def save_figure(figure, path, dpi=100) -> Path:
    """Save matplotlib ``figure`` at ``path`` atomically (format from suffix); the path."""
    with atomic_path(path) as temporary:
        figure.savefig(temporary, dpi=dpi)
    return Path(path)
