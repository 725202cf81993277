"""The ``ecuboost`` command line: one module per subcommand, imported only when used.

Errors: one line, exit code 2, outputs taken back; SIGINT / SIGTERM: exit code 130 / 143.
"""

import argparse
import importlib
import signal
import sys

from ecuboost.atomicfile import output_set
from ecuboost.errors import RECEIVED, EcuboostError, Interrupted, raise_if_received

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


def _interrupt(signum, frame):
    """Raise Interrupted, ignoring further signals so cleanup runs."""
    for other in (signal.SIGINT, signal.SIGTERM):
        signal.signal(other, signal.SIG_IGN)
    RECEIVED.append(Interrupted(signum))
    raise RECEIVED[-1]


def _os_error_line(exc) -> str:
    """An OSError as one line: file(s) and reason."""
    names = [str(n) for n in (exc.filename, exc.filename2) if n is not None]
    return f"{' -> '.join(names) or 'file'}: {exc.strerror or exc}"


def _one_line(text) -> str:
    """``text`` on one line, unprintable characters escaped."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in str(text))


def _run(name, argv) -> int:
    """Run command ``name``: failures become one line and an exit code."""
    RECEIVED.clear()
    previous = {s: signal.signal(s, _interrupt) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        module = importlib.import_module(f"ecuboost.cli.{MODULES.get(name, name)}")
        parser = argparse.ArgumentParser(prog=f"ecuboost {name}", description=COMMANDS[name])
        module.add_arguments(parser)
        args = parser.parse_args(argv)
        with output_set(keep_on_interrupt=name in WRITES_WHAT_RAN):
            code = int(module.run(args) or 0)
            raise_if_received()  # a signal whose exception a C callback dropped still ends the command
        return code
    except (EcuboostError, OSError) as exc:
        if RECEIVED:  # the signal landed inside a parser that turned it into a data or I/O error
            print(f"ecuboost {name}: {RECEIVED[0]}", file=sys.stderr)
            return RECEIVED[0].exit_code
        line = _os_error_line(exc) if isinstance(exc, OSError) and not isinstance(exc, EcuboostError) else exc
        print(f"ecuboost {name}: error: {_one_line(line)}", file=sys.stderr)
        return 2
    except Interrupted as exc:
        print(f"ecuboost {name}: {exc}", file=sys.stderr)
        return exc.exit_code
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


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
