"""Memory and plant-step budgets a run must fit, checked before anything is allocated."""

from ecuboost.errors import BudgetExceeded

MEMORY_BYTES = 4 * 2**30
"""Largest memory (bytes) the arrays of one run may take: 4 GiB."""
PLANT_STEPS = 5e8
"""Most plant steps one run may take: 5e8 (about 6 days of engine time at the 1 ms default step)."""


def _gib(nbytes) -> str:
    """``nbytes`` in GiB, as text."""
    return f"{nbytes / 2**30:.3g} GiB"


def check_memory(nbytes, what, where) -> None:
    """BudgetExceeded naming ``where``, ``what`` if ``nbytes`` exceed MEMORY_BYTES."""
    if not nbytes <= MEMORY_BYTES:
        raise BudgetExceeded(f"{where}: {what} would need {_gib(nbytes)}, more than the {_gib(MEMORY_BYTES)} "
                             "a run may use")


def check_steps(steps, what, where) -> None:
    """BudgetExceeded naming ``where``, ``what`` if ``steps`` exceed PLANT_STEPS."""
    if not steps <= PLANT_STEPS:
        raise BudgetExceeded(f"{where}: {what} would take {steps:.3g} plant steps, more than the {PLANT_STEPS:.3g} "
                             "a run may take")
