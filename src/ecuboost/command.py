"""One command run with the project's exit codes: 0, 2 with one line on bad input, 130 / 143 on SIGINT / SIGTERM."""

import signal
import sys

from ecuboost.errors import RECEIVED, EcuboostError, Interrupted


def _interrupt(signum, _frame):
    """Signal handler: ignore further SIGINT / SIGTERM so cleanup runs, and raise Interrupted."""
    for other in (signal.SIGINT, signal.SIGTERM):
        signal.signal(other, signal.SIG_IGN)
    RECEIVED.append(Interrupted(signum))
    raise RECEIVED[-1]


def one_line(text) -> str:
    """``text`` on one line, unprintable characters escaped."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in str(text))


def os_error_line(exc) -> str:
    """An OSError as one line: file(s) and reason."""
    names = [str(n) for n in (exc.filename, exc.filename2) if n is not None]
    return f"{' -> '.join(names) or 'file'}: {exc.strerror or exc}"


def run_command(prog, body) -> int:
    """Run ``body()`` (its exit code, None for 0) as command ``prog``, printing any failure as one line."""
    RECEIVED.clear()
    previous = {s: signal.signal(s, _interrupt) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        return int(body() or 0)
    except (EcuboostError, OSError) as exc:
        if RECEIVED:  # the signal landed inside a reader that turned it into a data or I/O error
            print(f"{prog}: {RECEIVED[0]}", file=sys.stderr)
            return RECEIVED[0].exit_code
        line = os_error_line(exc) if isinstance(exc, OSError) and not isinstance(exc, EcuboostError) else exc
        print(f"{prog}: error: {one_line(line)}", file=sys.stderr)
        return 2
    except Interrupted as exc:
        print(f"{prog}: {exc}", file=sys.stderr)
        return exc.exit_code
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
