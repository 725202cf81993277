"""Seeded sweep of malformed files through every file-reading command (marker ``slow``).

Each case mutates one good input (truncation, flipped or inserted bytes, a dropped or doubled line,
a number replaced by junk) and runs the command as a process. Required: no traceback; an exit code
of 0, 1 (a documented rejection) or 2 with exactly one error line; after a failure no output file
and no temporary file. The summary line gives cases / clear errors / tracebacks.
"""

import random
import re
import shutil

import pytest

from ecuboost.can.database import default_dbc_path

from faults import SCENARIOS, ROOT, bus_log, files_under, one_line_error, run_process, step_csv

DATA = ROOT / "src" / "ecuboost" / "data"
SEEDS = range(12)
JUNK = ["nan", "inf", "-1e308", "1e999", '"x"', "", "0x1F", "--", "[]", "{", "é", "\x00"]


def _mutate(data: bytes, rng) -> bytes:
    """Return ``data`` with one random fault: truncated, bytes flipped or inserted, a line dropped or doubled, junk for a number."""
    kind = rng.randrange(6)
    if kind == 0:
        return data[: rng.randrange(len(data))]
    if kind == 1:
        out = bytearray(data)
        for _ in range(rng.randint(1, 8)):
            out[rng.randrange(len(out))] = rng.randrange(256)
        return bytes(out)
    if kind == 2:
        at = rng.randrange(len(data))
        return data[:at] + bytes(rng.randrange(256) for _ in range(rng.randint(1, 16))) + data[at:]
    lines = data.split(b"\n")
    i = rng.randrange(len(lines))
    if kind == 3:
        return b"\n".join(lines[:i] + lines[i + 1:])
    if kind == 4:
        return b"\n".join(lines[:i] + [lines[i]] + lines[i:])
    numbers = [m for m in re.finditer(rb"-?\d+(\.\d+)?(e-?\d+)?", data)]
    if not numbers:
        return data[:-1]
    m = rng.choice(numbers)
    return data[: m.start()] + rng.choice(JUNK).encode() + data[m.end():]


def _targets(d):
    """Return (name, good file, argv builder(input, out dir)) for every file-reading command input."""
    scenario, model, cal = SCENARIOS / "duty_steps.toml", DATA / "plant.toml", DATA / "default_cal.toml"
    (d / "ticks.csv").write_text("t,p_ref,p_ic,N\n" + "".join(f"{0.01 * k:.2f},150,{140 + k % 5},3000\n"
                                                             for k in range(200)))
    step_csv(d / "step.csv")
    bus_log(d / "log.blf")
    bus_log(d / "log.asc")
    return [
        ("identify CSV", d / "step.csv", lambda f, o: ["identify", f, "--json", o / "id.json"]),
        ("replay CSV", d / "ticks.csv", lambda f, o: ["replay", f, "-o", o / "out.csv"]),
        ("replay --cal", cal, lambda f, o: ["replay", d / "ticks.csv", "--cal", f, "-o", o / "out.csv"]),
        ("sim --scenario", scenario, lambda f, o: ["sim", "--scenario", f, "-o", o / "out.csv"]),
        ("sim --model", model, lambda f, o: ["sim", "--scenario", scenario, "--model", f, "-o", o / "out.csv"]),
        ("analyze BLF", d / "log.blf", lambda f, o: ["analyze", f, "--json", o / "r.json"]),
        ("analyze ASC", d / "log.asc", lambda f, o: ["analyze", f, "--json", o / "r.json"]),
        ("analyze --dbc", default_dbc_path(), lambda f, o: ["analyze", d / "log.blf", "--dbc", f, "--json",
                                                            o / "r.json"]),
        ("bench --scenario", SCENARIOS / "bench_short.toml", lambda f, o: ["bench", "--scenario", f, "-o", o / "run"]),
        ("ecu --cal", cal, lambda f, o: ["ecu", "--interface", "virtual", "--channel", "sweep-virtual",
                                         "--duration", "0.05", "--cal", f, "--stats", o / "s.json"]),
    ]


@pytest.mark.slow
def test_malformed_files_give_no_traceback_and_no_partial_output(tmp_path):
    d = tmp_path / "good"
    d.mkdir()
    counts = {"cases": 0, "clear errors": 0, "rejected": 0, "accepted": 0, "tracebacks": 0}
    failures = []
    for name, good, argv in _targets(d):
        for seed in SEEDS:
            rng = random.Random(f"{name}/{seed}")
            case = tmp_path / f"case-{counts['cases']}"
            out = case / "out"
            out.mkdir(parents=True)
            bad = case / good.name
            bad.write_bytes(_mutate(good.read_bytes(), rng))
            result = run_process(argv(bad, out), timeout=600)
            counts["cases"] += 1
            if "Traceback" in result.stderr:
                counts["tracebacks"] += 1
                failures.append(f"{name} seed {seed}: {result.stderr.strip().splitlines()[-1]}")
            elif result.returncode == 2:
                one_line_error(argv(bad, out)[0], result.stderr)
                counts["clear errors"] += 1
                assert files_under(out) == set(), (name, seed, result.stderr)
            elif result.returncode == 1:
                counts["rejected"] += 1
            else:
                assert result.returncode == 0, (name, seed, result.returncode, result.stderr)
                counts["accepted"] += 1
                assert not [p for p in files_under(out) if p.name.startswith(".")], (name, seed)
            shutil.rmtree(case)
    print("fault sweep: " + ", ".join(f"{k} {v}" for k, v in counts.items()))
    assert not failures, failures
