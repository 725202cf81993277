"""How ecuboost's compiled functions are built.

``kernel`` is ``numba.njit`` with: on-disk cache; no reference counting (``_nrt=False``), so a
kernel cannot allocate — compilation fails if it tries — and carries no per-call refcount
traffic; numpy error model, so divisions are not checked (every divisor is a validated positive
quantity: axis spacing, ``e2 - e1``, ``Tf + Ts``). ``array_kernel`` is the cached ``numba.njit``
for functions that return new arrays (whole-record evaluations), ``released_kernel`` one that releases the
GIL while it runs. Both are cached under a key that
covers every ecuboost source the function imports (:mod:`ecuboost.numeric.cachekey`).
"""

from ecuboost.numeric.cachekey import closure_cached

kernel = closure_cached(error_model="numpy", _nrt=False)
"""Decorator for allocation-free scalar and in-place functions."""

array_kernel = closure_cached()
"""Decorator for compiled functions that allocate their result arrays."""

released_kernel = closure_cached(nogil=True)
"""``array_kernel`` that releases the GIL while it runs (a long simulation in a second thread)."""
