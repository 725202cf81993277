"""Exceptions raised by ecuboost.

All of them derive from :class:`EcuboostError`, so a caller can catch one type::

    EcuboostError
     ├── CalibrationError   (also ValueError)  bad calibration file: names file and key
     ├── DataFormatError    (also ValueError)  bad CSV / log file: names file, line, column or frame
 ├── ChannelMapError    (also ValueError)  bad channel map or a channel it names that the log lacks
     ├── ScenarioError      (also ValueError)  bad scenario file: names file and key
     ├── ModelParameterError(also ValueError)  bad plant/model parameter file: names file and key
     ├── ExperimentRejected                     an identification experiment is unusable: says why
     └── BusError                               CAN bus trouble (setup, bus-off, codec)
"""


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
