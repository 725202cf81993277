"""The decorators of ecuboost's compiled functions, cached by source closure (``cachekey``).

``kernel`` cannot allocate (``_nrt=False``) and does not check divisions (numpy error model):
every divisor is a validated positive quantity.
"""

from ecuboost.numeric.cachekey import closure_cached

kernel = closure_cached(error_model="numpy", _nrt=False)
"""Decorator for allocation-free scalar and in-place functions."""

array_kernel = closure_cached()
"""Decorator for compiled functions that allocate their result arrays."""

released_kernel = closure_cached(nogil=True)
"""``array_kernel`` that releases the GIL while it runs (a long simulation in a second thread)."""
