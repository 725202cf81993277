"""Exceptions raised by ecuboost.

All of them derive from :class:`EcuboostError`, so a caller can catch one type::

    EcuboostError
     ├── CalibrationError   (also ValueError)  bad calibration file: names file and key
     ├── DataFormatError    (also ValueError)  bad CSV / log file: names file, line, column or frame
 ├── ChannelMapError    (also ValueError)  bad channel map or a channel it names that the log lacks
     ├── ScenarioError      (also ValueError)  bad scenario file: names file and key
     ├── ModelParameterError(also ValueError)  bad plant/model parameter file: names file and key
     ├── ExperimentRejected                     an identification experiment is unusable: says why
     ├── BusError                               CAN bus trouble (setup, bus-off, codec)
     ├── OutputError                            an output file or directory cannot be written: names it
     ├── BudgetExceeded     (also ValueError)  a run would need more memory or time than allowed: says how much
     └── SimulationDiverged                     a simulation produced a non-finite state: names time and state

    Interrupted (a BaseException, like KeyboardInterrupt)  SIGINT / SIGTERM arrived: names the signal
"""

import numbers
import signal


def shown(value) -> str:
    """Return ``value`` as a message shows it: numbers plainly (no numpy type names), lists elementwise, else repr."""
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(shown(v) for v in value) + "]"
    if isinstance(value, numbers.Integral) and not isinstance(value, bool):
        return repr(int(value))
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        return repr(float(value))
    return repr(value)


class EcuboostError(Exception):
    """Base class of every error ecuboost raises on purpose."""


class CalibrationError(EcuboostError, ValueError):
    """A calibration file is malformed or inconsistent."""


class DataFormatError(EcuboostError, ValueError):
    """A measured-data CSV or bus log cannot be used as it is."""


class ChannelMapError(EcuboostError, ValueError):
    """A channel map is malformed, or names a channel, unit or column the log cannot give."""


class ScenarioError(EcuboostError, ValueError):
    """A scenario file is malformed or inconsistent."""


class ModelParameterError(EcuboostError, ValueError):
    """A plant or model parameter file is malformed or inconsistent."""


class ExperimentRejected(EcuboostError):
    """A step experiment cannot be used for identification; the message says why."""


class BusError(EcuboostError):
    """Setting up or using a CAN bus failed."""


class OutputError(EcuboostError):
    """An output file or directory cannot be written; nothing partial is left."""


class BudgetExceeded(EcuboostError, ValueError):
    """A run would need more memory or time than the stated budget; refused before it starts."""


class SimulationDiverged(EcuboostError):
    """A simulation produced a non-finite state; the message names the time and the state."""


class Interrupted(BaseException):
    """SIGINT or SIGTERM ended a command; ``signum`` is the signal, the exit code 128 + signum."""

    def __init__(self, signum, detail=""):
        self.signum = signum
        self.name = signal.Signals(signum).name
        super().__init__(f"interrupted by {self.name}" + (f": {detail}" if detail else ""))

    @property
    def exit_code(self) -> int:
        """Return the shell's exit code for this signal (130 for SIGINT, 143 for SIGTERM)."""
        return 128 + self.signum


RECEIVED = []
"""Interrupted raised by the command line's signal handler during the current command. A library that runs Python
inside a C callback (numba's cache, ctypes) drops an exception raised there, so the list keeps it."""


def raise_if_received() -> None:
    """Raise the Interrupted the command line's handler raised, if any (it may have been dropped on its way)."""
    if RECEIVED:
        raise RECEIVED[0]
