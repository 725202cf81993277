"""Entry point of a bench peer process: ``python -m ecuboost.hil.peerprocess plant|ecu SPEC_JSON``.

Exit 0, 2 with one line on bad input, 130 / 143 on SIGINT / SIGTERM (stats partial); heavy imports
wait for the signal handlers.
"""

import signal
import sys

from ecuboost.errors import RECEIVED, EcuboostError, Interrupted

USAGE = "usage: python -m ecuboost.hil.peerprocess plant|ecu SPEC_JSON"


def _interrupt(signum, _frame):
    """Signal handler: ignore further SIGINT / SIGTERM and raise Interrupted."""
    for other in (signal.SIGINT, signal.SIGTERM):
        signal.signal(other, signal.SIG_IGN)
    RECEIVED.append(Interrupted(signum))
    raise RECEIVED[-1]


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
    name = argv[0] if argv else "peer"
    RECEIVED.clear()
    previous = {s: signal.signal(s, _interrupt) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        if len(argv) != 2:
            print(USAGE, file=sys.stderr)
            return 2
        run(*argv)
        return 0
    except (EcuboostError, OSError) as exc:
        if RECEIVED:  # the signal landed inside a reader that turned it into a data or I/O error
            print(f"ecuboost {name}: {RECEIVED[0]}", file=sys.stderr)
            return RECEIVED[0].exit_code
        reason = f"{exc.filename}: {exc.strerror}" if isinstance(exc, OSError) and exc.filename else str(exc)
        print(f"ecuboost {name}: error: {' '.join(reason.split())}", file=sys.stderr)
        return 2
    except Interrupted as exc:
        print(f"ecuboost {name}: {exc}", file=sys.stderr)
        return exc.exit_code
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


if __name__ == "__main__":
    sys.exit(main())
