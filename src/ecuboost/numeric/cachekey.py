"""A numba cache key that covers every source a compiled function calls, not only its own file.

numba keys a cached function by the hash of its own source file, so an edit in a function of
another module that it calls (and numba inlines) would load stale machine code. For functions in
the ecuboost package the key here is the hash of the function's file together with every ecuboost
module that file imports, directly or through other ecuboost modules (found by parsing their
``import`` statements). :func:`closure_cached` builds dispatchers whose cache uses this key; numba's
own locator list is left as it is, so nothing changes for any other function.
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
    """Return the source file of the ecuboost module ``name`` (dotted), or None if it is not one."""
    return _module_file_under(PACKAGE_ROOT, name)


@functools.lru_cache(maxsize=None)
def _module_file_under(root, name):
    """module_file of ``name`` in the package directory ``root`` (looked up once per process: every kernel's
    closure walk asks for the same modules)."""
    parts = name.split(".")
    if parts[0] != root.name:
        return None
    base = root.joinpath(*parts[1:])
    for candidate in (base.with_suffix(".py"), base / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


def imported_modules(path):
    """Return the dotted names of the ecuboost modules the source file ``path`` imports."""
    status = Path(path).stat()
    return _imports_at(Path(path), (status.st_mtime_ns, status.st_size))


@functools.lru_cache(maxsize=None)
def _imports_at(path, stamp):
    """imported_modules of ``path`` as its source is at ``stamp`` ((mtime, size): parsed once per version)."""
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
    """Return the sorted source files of ``path`` and every ecuboost module it reaches by imports."""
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
    """Return the sha256 digest over the sources in the closure of ``path`` (stamps: their (mtime, size))."""
    digest = hashlib.sha256()
    for source in source_closure(path):
        digest.update(str(source.relative_to(PACKAGE_ROOT)).encode())
        digest.update(source.read_bytes())
    return digest.digest()


def closure_stamp(path):
    """Return the cache stamp of source file ``path``: the digest over it and all it imports."""
    sources = source_closure(path)
    stamps = tuple((status.st_mtime_ns, status.st_size) for status in map(Path.stat, sources))
    return closure_digest(Path(path).resolve(), stamps)


class ClosureStampMixin:
    """Locator mixin: take over ecuboost functions only, stamped by their source closure."""

    def get_source_stamp(self):
        """The digest over the function's file and every ecuboost module it imports."""
        return closure_stamp(self._py_file)

    @classmethod
    def from_function(cls, py_func, py_file):
        """This locator for a function of the ecuboost package, None for any other."""
        try:
            Path(py_file).resolve().relative_to(PACKAGE_ROOT)
        except ValueError:
            return None
        return super().from_function(py_func, py_file)


class InTreeClosureLocator(ClosureStampMixin, IN_TREE_LOCATOR):
    """Cache next to the sources (``__pycache__``), keyed by the source closure."""


class UserDirClosureLocator(ClosureStampMixin, USER_DIR_LOCATOR):
    """Cache under ``NUMBA_CACHE_DIR``, keyed by the source closure."""


class ClosureCacheImpl(caching.CompileResultCacheImpl):
    """numba's compile-result cache with the closure-keyed locators tried first."""

    _locator_classes = [UserDirClosureLocator, InTreeClosureLocator, *caching.CompileResultCacheImpl._locator_classes]


class ClosureFunctionCache(caching.FunctionCache):
    """numba's function cache, keyed by the source closure (:class:`ClosureCacheImpl`)."""

    _impl_class = ClosureCacheImpl


def closure_cached(**options):
    """Return a decorator: ``numba.njit(**options)`` with an on-disk cache keyed by the source closure."""

    def decorate(py_func):
        """Compile-on-call dispatcher of ``py_func`` with the closure-keyed cache."""
        dispatcher = numba.njit(**options)(py_func)
        dispatcher._cache = ClosureFunctionCache(py_func)  # what njit(cache=True) sets, with our key
        return dispatcher

    return decorate
