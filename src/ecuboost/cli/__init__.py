"""The ``ecuboost`` command line: one module per subcommand, imported only when used.

Errors: one line, exit code 2, outputs taken back; SIGINT / SIGTERM: exit code 130 / 143.
"""

import argparse
import importlib
import sys

from ecuboost.atomicfile import output_set
from ecuboost.command import run_command
from ecuboost.errors import raise_if_received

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
    "fit": "fit the plant's physical parameters to logged records of your engine, write a model file",
    "a2l": "write the A2L of the ECU peer's XCP slave for a calibration",
    "channels": "list a log's channels (unit, rate, range), its records and a starter channel map",
    "import": "read any supported log through a channel map and write the measured-data CSV",
}
MODULES = {"import": "importlog"}
"""Subcommands whose module name differs from the command (``import`` is a Python keyword)."""
WRITES_WHAT_RAN = ("demo", "bench", "ecu", "plant")
"""Commands that keep what they wrote when ended by a signal (marked partial); others' outputs are taken back."""


def _overview() -> str:
    """Usage text listing every subcommand."""
    width = max(map(len, COMMANDS))
    rows = "\n".join(f"  {name:<{width}}  {text}" for name, text in COMMANDS.items())
    return f"usage: ecuboost COMMAND [options]\n\ncommands:\n{rows}\n\n'ecuboost COMMAND --help' shows a command's options."


def _run(name, argv) -> int:
    """Run command ``name``: failures become one line and an exit code."""
    def body():
        module = importlib.import_module(f"ecuboost.cli.{MODULES.get(name, name)}")
        parser = argparse.ArgumentParser(prog=f"ecuboost {name}", description=COMMANDS[name])
        module.add_arguments(parser)
        args = parser.parse_args(argv)
        with output_set(keep_on_interrupt=name in WRITES_WHAT_RAN):
            code = module.run(args)
            raise_if_received()  # a signal whose exception a C callback dropped still ends the command
        return code

    return run_command(f"ecuboost {name}", body)


def main(argv=None) -> int:
    """Run one subcommand; its exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(_overview())
        return 0 if argv else 2
    name = argv[0]
    if name not in COMMANDS:
        print(f"ecuboost: unknown command {name!r}\n\n{_overview()}", file=sys.stderr)
        return 2
    return _run(name, argv[1:])


if __name__ == "__main__":
    sys.exit(main())
