"""Exceptions raised by ecuboost, all under :class:`EcuboostError`::

    EcuboostError
     ├── CalibrationError      (also ValueError)
     ├── DataFormatError       (also ValueError)
     ├── ChannelMapError       (also ValueError)
     ├── ScenarioError         (also ValueError)
     ├── ModelParameterError   (also ValueError)
     ├── ExperimentRejected
     ├── BusError
     ├── OutputError
     ├── BudgetExceeded        (also ValueError)
     └── SimulationDiverged
    Interrupted (BaseException: SIGINT / SIGTERM)
"""

import numbers
import signal


def shown(value) -> str:
    """``value`` as messages show it: plain numbers, lists elementwise, else repr."""
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(shown(v) for v in value) + "]"
    if isinstance(value, numbers.Integral) and not isinstance(value, bool):
        return repr(int(value))
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        return repr(float(value))
    return repr(value)


class EcuboostError(Exception):
    """Base of every error ecuboost raises on purpose."""


class CalibrationError(EcuboostError, ValueError):
    """Calibration file malformed or inconsistent; names file and key."""


class DataFormatError(EcuboostError, ValueError):
    """CSV or log unusable; names file, line, column or frame."""


class ChannelMapError(EcuboostError, ValueError):
    """Channel map malformed, or names what the log cannot give."""


class ScenarioError(EcuboostError, ValueError):
    """Scenario file malformed or inconsistent; names file and key."""


class ModelParameterError(EcuboostError, ValueError):
    """Plant or model parameter file malformed; names file and key."""


class ExperimentRejected(EcuboostError):
    """Step experiment unusable for identification."""


class BusError(EcuboostError):
    """CAN bus setup or use failed."""


class OutputError(EcuboostError):
    """Output not writable; nothing partial left."""


class BudgetExceeded(EcuboostError, ValueError):
    """Run over its memory or time budget; refused before it starts."""


class SimulationDiverged(EcuboostError):
    """Simulation state not finite; names time and state."""


class Interrupted(BaseException):
    """SIGINT or SIGTERM ended a command; exit code 128 + ``signum``."""

    def __init__(self, signum, detail=""):
        self.signum = signum
        self.name = signal.Signals(signum).name
        super().__init__(f"interrupted by {self.name}" + (f": {detail}" if detail else ""))

    @property
    def exit_code(self) -> int:
        """Shell exit code: 130 for SIGINT, 143 for SIGTERM."""
        return 128 + self.signum


RECEIVED = []
"""Interrupted raised by the signal handler this command; kept because C callbacks (numba, ctypes) drop it."""


def raise_if_received() -> None:
    """Raise the Interrupted the handler raised, if any (it may have been dropped)."""
    if RECEIVED:
        raise RECEIVED[0]
