"""Test-session set-up: one BLAS thread per process (the suite's numpy work is small; threads only contend)."""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


def pytest_terminal_summary(terminalreporter):
    """The hidden-effect rates per generator, record length and effect, when those tests ran."""
    import rates

    lines = rates.table()
    if lines:
        terminalreporter.write_sep("-", "hidden-effect rates (detected: supported, parameters in tolerance, "
                                        "held-out gain > 0)")
        for line in lines:
            terminalreporter.write_line(line)
