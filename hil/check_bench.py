"""Check a bench run: RUN/metrics.json against hil/bench-bounds.toml [run], a baseline run's against
[baseline], and the run's bus log against an independent candump -L recording of the same bus.

usage: check_bench.py RUN [--bounds TOML] [--baseline BASE_RUN] [--candump LOG]
Prints one line per check; exits 1 if any fails, 2 if an input is missing or malformed.
"""

import argparse
import json
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import can

from ecuboost.hil.metrics import METRIC_KEYS

HIL = Path(__file__).resolve().parent
DBC = HIL.parent / "dbc" / "ecuboost.dbc"


def check_limit(name, value, limit) -> str | None:
    """Return why ``value`` of metric ``name`` breaks ``limit`` ({equals, min, max, max_abs}), or None if it holds."""
    if "equals" in limit:
        return None if value == limit["equals"] else f"{name} = {value}, not {limit['equals']}"
    if value is None:
        return f"{name} is null"
    if "max_abs" in limit and abs(value) > limit["max_abs"]:
        return f"|{name}| = {abs(value):.4g} > {limit['max_abs']:g}"
    if "max" in limit and value > limit["max"]:
        return f"{name} = {value:.4g} > {limit['max']:g}"
    if "min" in limit and value < limit["min"]:
        return f"{name} = {value:.4g} < {limit['min']:g}"
    return None


def _describe(limit) -> str:
    """Return a limit table as text, e.g. 'max=15'."""
    return " ".join(f"{key}={value}" if isinstance(value, bool) else f"{key}={value:g}" for key, value in limit.items())


def check_metrics(label, metrics, limits) -> list[tuple[str, str | None]]:
    """Return (check, failure or None) for the metrics.json keys and each of ``limits`` on ``metrics``."""
    results = [(f"{label} metrics.json has {key}", None if key in metrics else "missing") for key in METRIC_KEYS]
    for name, limit in limits.items():
        if name == "steps":  # [SECTION.steps.KEY]: a limit on KEY of every reference step
            for key, step_limit in limit.items():
                for step in metrics.get("steps", []):
                    what = f"step at {step['t_s']:.3g} s {key}"
                    results.append((f"{label} {what} {_describe(step_limit)}",
                                    check_limit(what, step.get(key), step_limit)))
            continue
        results.append((f"{label} {name} {_describe(limit)}", check_limit(name, metrics.get(name), limit)))
    if "frames_sent" in metrics:
        lost = metrics["frames_sent"] - metrics.get("frames_logged", 0)
        results.append((f"{label} every frame sent is in the log", f"{lost} frames missing" if lost else None))
    return results


def frames(path) -> list[tuple[int, bytes]]:
    """Return (arbitration id, data) of every data frame in the python-can readable log at ``path``."""
    return [(m.arbitration_id, bytes(m.data)) for m in can.LogReader(str(path)) if not m.is_error_frame]


def check_recording(bench_log, candump_log) -> tuple[str, str | None]:
    """Return (check, failure or None): both logs hold the same frames, in the same order per frame ID.

    Frames of different IDs come from different processes, and the kernel may hand two of them
    to two sockets in either order; each ID's own sequence is fixed by its one sender.
    """
    ours, theirs = frames(bench_log), frames(candump_log)
    check = f"{bench_log.name} ({len(ours)} frames) and {candump_log.name} ({len(theirs)} frames) agree"
    if not ours:
        return check, "the bench log is empty"
    by_id = {}
    for source, log in (("ours", ours), ("theirs", theirs)):
        for frame_id, data in log:
            by_id.setdefault(frame_id, {"ours": [], "theirs": []})[source].append(data)
    differ = sorted(f"0x{frame_id:X}" for frame_id, seqs in by_id.items() if seqs["ours"] != seqs["theirs"])
    return check, f"frame IDs {', '.join(differ)} differ" if differ else None


def check_cantools_decode(candump_log, dbc=DBC) -> tuple[str, str | None]:
    """Return (check, failure or None): ``python -m cantools decode`` names a DBC message for every line."""
    with open(candump_log) as stdin:
        proc = subprocess.run([sys.executable, "-m", "cantools", "decode", "--single-line", str(dbc)],
                              stdin=stdin, capture_output=True, text=True, timeout=900)
    total = len(Path(candump_log).read_text().splitlines())
    decoded = sum(bool(re.search(r":: \w+\(", line)) for line in proc.stdout.splitlines())
    check = f"cantools decode {Path(candump_log).name}: {decoded} of {total} frames decoded"
    if proc.returncode != 0:
        return check, f"exit {proc.returncode}: {proc.stderr.strip()[-300:]}"
    return check, None if decoded == total and total > 0 else "not every frame decoded"


def comparison(run, baseline) -> str:
    """Return the METRIC_KEYS of the run and the baseline side by side, as text."""
    def text(value):
        return "n/a" if value is None else f"{value:.4g}" if isinstance(value, float) else str(value)
    width = max(map(len, METRIC_KEYS))
    rows = [f"  {'metric':<{width}}  {'run':>10}  {'baseline':>10}"]
    rows += [f"  {key:<{width}}  {text(run.get(key)):>10}  {text(baseline.get(key)):>10}" for key in METRIC_KEYS]
    return "\n".join(rows)


def _load_json(path) -> dict:
    """Read a JSON object from ``path``; exit 2 naming the file if that fails."""
    try:
        return json.loads(Path(path).read_text())
    except (OSError, ValueError) as exc:
        sys.exit(f"check_bench: {path}: {exc}")


def main(argv=None) -> int:
    """Run the checks and print them; return 0 if all pass, 1 otherwise."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path, help="bench output directory RUN/")
    parser.add_argument("--bounds", type=Path, default=HIL / "bench-bounds.toml")
    parser.add_argument("--baseline", type=Path, help="RUN/ of the baseline run (same scenario, virtual bus)")
    parser.add_argument("--candump", type=Path, help="candump -L log of the same bus")
    args = parser.parse_args(argv)
    try:
        bounds = tomllib.loads(args.bounds.read_text())
    except (OSError, tomllib.TOMLDecodeError) as exc:
        sys.exit(f"check_bench: {args.bounds}: {exc}")
    metrics = _load_json(args.run / "metrics.json")
    results = check_metrics("run", metrics, bounds.get("run", {}))
    if args.baseline:
        baseline = _load_json(args.baseline / "metrics.json")
        results += check_metrics("baseline", baseline, bounds.get("baseline", {}))
        print(comparison(metrics, baseline))
    if args.candump:
        results.append(check_recording(args.run / metrics.get("log", "bus.blf"), args.candump))
        results.append(check_cantools_decode(args.candump))
    for check, failure in results:
        print(f"  {'FAIL' if failure else 'ok  '} {check}" + (f": {failure}" if failure else ""))
    failed = sum(failure is not None for _, failure in results)
    print(f"check_bench: {failed} of {len(results)} checks fail" if failed else
          f"check_bench: all {len(results)} checks hold")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
