"""How the controller's compiled functions are built.

``kernel`` is ``numba.njit`` with: on-disk cache; no reference counting (``_nrt=False``), so a
kernel cannot allocate — compilation fails if it tries — and carries no per-call refcount
traffic; numpy error model, so divisions are not checked (every divisor is a validated positive
calibration quantity: axis spacing, ``e2 - e1``, ``Tf + Ts``).
"""

import numba

kernel = numba.njit(cache=True, error_model="numpy", _nrt=False)
"""Decorator for the allocation-free controller functions."""
