"""Tests of the numba cache key: a compiled function's key covers every ecuboost source it imports."""

import os
import subprocess
import sys

from ecuboost.controller import tick
from ecuboost.numeric import cachekey


def make_package(root):
    """A throw-away package 'ecuboost' with a kernel module importing a helper module, under root."""
    package = root / "ecuboost"
    (package / "core").mkdir(parents=True)
    (package / "__init__.py").write_text("")
    (package / "core" / "__init__.py").write_text("")
    (package / "core" / "helper.py").write_text("def twice(x):\n    return 2 * x\n")
    (package / "kernel.py").write_text("from ecuboost.core.helper import twice\n\ndef f(x):\n    return twice(x)\n")
    (package / "unrelated.py").write_text("X = 1\n")
    return package


def test_closure_follows_imports_and_package_inits(tmp_path, monkeypatch):
    package = make_package(tmp_path)
    monkeypatch.setattr(cachekey, "PACKAGE_ROOT", package)
    names = {str(path.relative_to(package)) for path in cachekey.source_closure(package / "kernel.py")}
    assert names == {"kernel.py", os.path.join("core", "__init__.py"), os.path.join("core", "helper.py")}


def test_stamp_changes_with_a_called_module_only(tmp_path, monkeypatch):
    package = make_package(tmp_path)
    monkeypatch.setattr(cachekey, "PACKAGE_ROOT", package)
    before = cachekey.closure_stamp(package / "kernel.py")
    (package / "unrelated.py").write_text("X = 2\n")
    assert cachekey.closure_stamp(package / "kernel.py") == before
    (package / "core" / "helper.py").write_text("def twice(x):\n    return x + x + 0\n")
    assert cachekey.closure_stamp(package / "kernel.py") != before


def test_package_kernels_use_the_closure_locator():
    locator = tick._cache._impl.locator  # the dispatcher of a package kernel
    assert isinstance(locator, cachekey.ClosureStampMixin)
    closure = {path.name for path in cachekey.source_closure(locator._py_file)}
    assert {"tick.py", "tables.py", "layout.py"} <= closure


def test_functions_outside_the_package_keep_numbas_locators(tmp_path):
    outside = tmp_path / "mod.py"
    outside.write_text("def g():\n    return 1\n")
    assert cachekey.InTreeClosureLocator.from_function(lambda: 1, str(outside)) is None


def test_numbas_own_locator_list_is_untouched():
    from numba.core import caching

    own = caching.CompileResultCacheImpl._locator_classes
    assert not any(issubclass(locator, cachekey.ClosureStampMixin) for locator in own)


def test_a_cached_kernel_reloads_from_the_closure_keyed_cache(tmp_path):
    script = (
        "import numpy as np\n"
        "from ecuboost.numeric.tables import interp_clamped\n"
        "v = interp_clamped(1.5, np.array([1.0, 2.0]), np.array([10.0, 20.0]))\n"
        "print(v, interp_clamped.stats.cache_hits.most_common(1))\n"
    )
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    first = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, check=True)
    second = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, check=True)
    assert first.stdout.startswith("15.0 []")
    assert second.stdout.startswith("15.0 [(") and any(tmp_path.joinpath("cache").rglob("*.nbi"))
