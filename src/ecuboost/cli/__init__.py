"""The ``ecuboost`` command line: one module per subcommand, imported only when used.

Each subcommand module ``ecuboost.cli.<name>`` has ``add_arguments(parser)`` and
``run(args) -> int``. A broken optional dependency therefore breaks one command only.
Errors derived from :class:`ecuboost.errors.EcuboostError` are printed as one line
naming what was wrong, with exit code 2.
"""

import argparse
import importlib
import sys

from ecuboost.errors import EcuboostError

COMMANDS = {
    "demo": "run the HIL bench on the default scenario and calibration, print metrics",
    "replay": "run the controller tick over logged inputs (any log ecuboost reads)",
    "sim": "simulate the plant (open or closed loop) from a scenario file",
    "plant": "run the plant simulator as a CAN bus peer",
    "ecu": "run the controller as a CAN bus peer on its own clock",
    "bench": "run plant and ECU peers over a CAN bus, record and evaluate the run",
    "identify": "identify a second-order process model from one logged duty step",
    "tune": "run step experiments, identify, compute IMC-PID gains, write a calibration",
    "analyze": "find where the simulation disagrees with measured data, and why",
    "a2l": "write the A2L of the ECU peer's XCP slave for a calibration",
    "channels": "list a log's channels (unit, rate, range), its records and a starter channel map",
    "import": "read any supported log through a channel map and write the measured-data CSV",
}
MODULES = {"import": "importlog"}
"""Subcommands whose module name differs from the command (``import`` is a Python keyword)."""


def _overview() -> str:
    """Return the usage text listing every subcommand."""
    width = max(map(len, COMMANDS))
    rows = "\n".join(f"  {name:<{width}}  {text}" for name, text in COMMANDS.items())
    return f"usage: ecuboost COMMAND [options]\n\ncommands:\n{rows}\n\n'ecuboost COMMAND --help' shows a command's options."


def main(argv=None) -> int:
    """Parse ``argv`` (default: sys.argv[1:]), run one subcommand, return its exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(_overview())
        return 0 if argv else 2
    name = argv[0]
    if name not in COMMANDS:
        print(f"ecuboost: unknown command {name!r}\n\n{_overview()}", file=sys.stderr)
        return 2
    module = importlib.import_module(f"ecuboost.cli.{MODULES.get(name, name)}")
    parser = argparse.ArgumentParser(prog=f"ecuboost {name}", description=COMMANDS[name])
    module.add_arguments(parser)
    args = parser.parse_args(argv[1:])
    try:
        return int(module.run(args) or 0)
    except EcuboostError as exc:
        print(f"ecuboost {name}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
