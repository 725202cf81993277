"""Entry point of a bench peer process: ``python -m ecuboost.hil.peerprocess plant|ecu SPEC_JSON``.

Exit 0, 2 with one line on bad input, 130 / 143 on SIGINT / SIGTERM (stats partial); heavy imports
wait for the signal handlers.
"""

import sys

from ecuboost.command import run_command
from ecuboost.errors import Interrupted

USAGE = "usage: python -m ecuboost.hil.peerprocess plant|ecu SPEC_JSON"


def _run_ecu(spec) -> None:
    """Run the ECU of ``spec``; its learned table is written back, also when a signal ends it."""
    from ecuboost.calibration import load_calibration
    from ecuboost.controller import start_table, write_learned
    from ecuboost.hil.serve import run_ecu

    cal = load_calibration(spec.cal_path)
    learned = start_table(spec.learned_path, cal) if spec.learned_path else None
    try:
        run_ecu(spec, cal, learned)
    except Interrupted:  # a signal is the ECU's normal end: its learned table is still written
        if learned is not None:
            write_learned(spec.learned_path, cal, learned)
        raise
    if learned is not None:
        write_learned(spec.learned_path, cal, learned)


def run(name, text) -> None:
    """Run peer ``name`` from JSON ``text``; EcuboostError on bad input, Interrupted on a signal."""
    from ecuboost.hil.peerspec import from_json

    spec = from_json(name, text)
    from ecuboost.atomicfile import output_set
    from ecuboost.hil.serve import run_plant

    with output_set(keep_on_interrupt=True):
        run_plant(spec) if name == "plant" else _run_ecu(spec)


def main(argv=None) -> int:
    """Run one peer process from ``argv`` (default: sys.argv[1:]); return its exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)

    def body():
        if len(argv) != 2:
            print(USAGE, file=sys.stderr)
            return 2
        return run(*argv)

    return run_command(f"ecuboost {argv[0] if argv else 'peer'}", body)


if __name__ == "__main__":
    sys.exit(main())
