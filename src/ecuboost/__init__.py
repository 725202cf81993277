"""ecuboost: boost-pressure control for turbocharged engines (wastegate actuator, PID, HIL, tuning)."""

__version__ = "0.1.0"
