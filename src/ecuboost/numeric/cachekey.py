"""numba cache keyed by a function's file and every ecuboost module it imports.

numba hashes only the function's own file: an edited inlined callee would load stale code.
"""

import ast
import functools
import hashlib
from pathlib import Path

import numba
from numba.core import caching

IN_TREE_LOCATOR = getattr(caching, "InTreeCacheLocator", None) or caching._InTreeCacheLocator
USER_DIR_LOCATOR = getattr(caching, "UserProvidedCacheLocator", None) or caching._UserProvidedCacheLocator
"""numba's cache machinery (public names since numba 0.63, underscored before)."""

PACKAGE_ROOT = Path(__file__).resolve().parent.parent
"""The ``ecuboost`` package directory."""


def module_file(name):
    """Source file of dotted ecuboost module ``name``, or None."""
    return _module_file_under(PACKAGE_ROOT, name)


@functools.lru_cache(maxsize=None)
def _module_file_under(root, name):
    """module_file under package directory ``root``, cached."""
    parts = name.split(".")
    if parts[0] != root.name:
        return None
    base = root.joinpath(*parts[1:])
    for candidate in (base.with_suffix(".py"), base / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


def imported_modules(path):
    """Dotted ecuboost modules that ``path`` imports."""
    status = Path(path).stat()
    return _imports_at(Path(path), (status.st_mtime_ns, status.st_size))


@functools.lru_cache(maxsize=None)
def _imports_at(path, stamp):
    """imported_modules of ``path`` at stamp (mtime, size)."""
    tree = ast.parse(path.read_bytes(), filename=str(path))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
            names.update(f"{node.module}.{alias.name}" for alias in node.names)
    return frozenset(name for name in names if name.split(".")[0] == PACKAGE_ROOT.name)


def source_closure(path):
    """Sorted files of ``path`` and all ecuboost modules it reaches."""
    seen, todo = set(), [Path(path).resolve()]
    while todo:
        current = todo.pop()
        if current in seen:
            continue
        seen.add(current)
        for name in imported_modules(current):
            parts = name.split(".")
            for depth in range(2, len(parts) + 1):  # the package __init__ files on the way run too
                found = module_file(".".join(parts[:depth]))
                if found is not None and found not in seen:
                    todo.append(found)
    return sorted(seen)


@functools.lru_cache(maxsize=None)
def closure_digest(path, stamps):
    """sha256 over the closure of ``path``; ``stamps`` key the lru cache."""
    digest = hashlib.sha256()
    for source in source_closure(path):
        digest.update(str(source.relative_to(PACKAGE_ROOT)).encode())
        digest.update(source.read_bytes())
    return digest.digest()


def closure_stamp(path):
    """Cache stamp of ``path``: digest of its import closure."""
    sources = source_closure(path)
    stamps = tuple((status.st_mtime_ns, status.st_size) for status in map(Path.stat, sources))
    return closure_digest(Path(path).resolve(), stamps)


class ClosureStampMixin:
    """Locator mixin for ecuboost functions, stamped by source closure."""

    def get_source_stamp(self):
        """Digest of the function's import closure."""
        return closure_stamp(self._py_file)

    @classmethod
    def from_function(cls, py_func, py_file):
        """This locator for ecuboost functions, else None."""
        try:
            Path(py_file).resolve().relative_to(PACKAGE_ROOT)
        except ValueError:
            return None
        return super().from_function(py_func, py_file)


class InTreeClosureLocator(ClosureStampMixin, IN_TREE_LOCATOR):
    """Cache in ``__pycache__``."""


class UserDirClosureLocator(ClosureStampMixin, USER_DIR_LOCATOR):
    """Cache under ``NUMBA_CACHE_DIR``."""


class ClosureCacheImpl(caching.CompileResultCacheImpl):
    """Compile-result cache trying closure locators first."""

    _locator_classes = [UserDirClosureLocator, InTreeClosureLocator, *caching.CompileResultCacheImpl._locator_classes]


class ClosureFunctionCache(caching.FunctionCache):
    """Function cache keyed by source closure."""

    _impl_class = ClosureCacheImpl


def closure_cached(**options):
    """Decorator: ``numba.njit(**options)`` with the closure-keyed disk cache."""

    def decorate(py_func):
        """Dispatcher of ``py_func`` with that cache."""
        dispatcher = numba.njit(**options)(py_func)
        dispatcher._cache = ClosureFunctionCache(py_func)  # what njit(cache=True) sets, with our key
        return dispatcher

    return decorate
