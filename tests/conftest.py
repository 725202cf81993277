"""Test-session set-up: one BLAS thread per process (the suite's numpy work is small; threads only contend)."""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
