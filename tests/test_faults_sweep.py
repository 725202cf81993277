"""Seeded sweep of malformed files through every file-reading command (marker ``slow``), one test per target.

A target is one input of one command that reads a file (logs in each format through identify, analyze, replay,
import and channels; scenarios, models, calibrations, learned tables, DBCs and signal and channel maps through sim,
analyze, bench, ecu, plant, tune and a2l). Its unmutated file must be accepted first; then each seed mutates it once
(truncation, flipped or inserted bytes, a dropped or doubled line, a number replaced by junk). The first seed runs
the command as a process, the others call ``ecuboost.cli.main`` in the test's process (an exception escaping it is
the traceback a process would print). Required: no traceback; an exit code of 0, 1 (a documented rejection) or 2
with exactly one error line; after a failure no output file and no temporary file. Each target prints its cases /
clear errors / rejections / accepted / tracebacks.
"""

import random
import re
import traceback
import warnings
from pathlib import Path

import pytest

import numpy as np
from asammdf import MDF, Signal
from scipy.io import savemat

from ecuboost.calibration import load_calibration
from ecuboost.cli import main
from ecuboost.can.database import default_dbc_path
from ecuboost.controller import write_learned, zero_table

from faults import SCENARIOS, ROOT, bus_log, files_under, one_line_error, run_process, step_csv
from mlgwriter import mlg_bytes

DATA = ROOT / "src" / "ecuboost" / "data"
FOREIGN = ROOT / "tests" / "data" / "foreign"
SEEDS = range(12)
PROCESS_SEEDS = SEEDS[:1]
"""Seeds whose case runs as a process (python -m ecuboost); the others run in the test's process."""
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


def _step_rows(n=800, Ts=0.01):
    """(t s, duty %, p_ic kPa) of a duty step 30 -> 50 % at 1 s with a first-order response, ``n`` rows."""
    t = np.arange(n) * Ts
    u = np.where(t < 1.0, 30.0, 50.0)
    y = 150.0 - np.where(t < 1.0, 0.0, 20.0 * (1.0 - np.exp(-(t - 1.0) / 0.3)))
    return t, u, y


LOG_FILES = {"MHD CSV": ("step_mhd.csv", None), "delimited ; text": ("step_semicolon.csv", "delimited_map.toml"),
             "MegaLogViewer .msl": ("step.msl", None), "MegaLogViewer .mlg": ("step.mlg", None),
             "MDF4": ("step.mf4", "mdf_map.toml"), "MATLAB .mat": ("step.mat", "mat_map.toml")}
"""Log format -> (file name, channel map file name or None) of the step in every log format besides the schema CSV."""


def _write_logs(d):
    """Write the same step in every format of LOG_FILES into directory ``d``."""
    t, u, y = _step_rows()
    (d / "step_mhd.csv").write_text(
        "#Ecu PRGID: TEST\nTime,RPM (RPM),Boost (Bar),Boost target (Bar),Amb pressure (Bar),WGDC After PID (%)\n"
        + "".join(f"{ti:.4f},3500,{(yi - 100.0) / 100:.5f},0,1.00000,{ui:.2f}\n" for ti, ui, yi in zip(t, u, y)))
    (d / "step_semicolon.csv").write_text("Time [s];Engine speed [rpm];Boost [bar];Duty [%]\n" + "".join(
        f"{ti:.3f};3500;{yi / 100:.5f};{ui:.1f}\n".replace(".", ",") for ti, ui, yi in zip(t, u, y)))
    (d / "step.msl").write_text('"MS3 Format 0566.06P"\n"Capture Date: Mon Apr 01 10:00:00 2024"\n'
                                "Time\tRPM\tMAP\tBaro\tBoost Duty\ns\tRPM\tkPa\tkPa\t%\n" + "".join(
                                    f"{ti:.3f}\t3500\t{yi:.2f}\t100.0\t{ui:.1f}\n" for ti, ui, yi in zip(t, u, y)),
                                encoding="cp1252")
    fields = [(4, "Time", "sec", 0.001, 0.0), (2, "RPM", "RPM", 1.0, 0.0), (2, "MAP", "kPa", 0.01, 0.0),
              (3, "Boost: Output", "%", 0.01, 0.0)]
    rows = [(int(round(ti * 1000)), 3500, int(round(yi / 0.01)), int(round(ui / 0.01))) for ti, ui, yi in zip(t, u, y)]
    (d / "step.mlg").write_bytes(mlg_bytes(2, fields, rows, [int(ti * 1e5) % 65536 for ti in t]))
    mdf = MDF(version="4.10")
    mdf.append([Signal(np.full(t.size, 3500.0), t, name="nmot", unit="1/min"),
                Signal(y * 10.0, t, name="pvdk", unit="hPa"), Signal(u, t, name="ldtvm", unit="%")], comment="100 Hz")
    mdf.save(d / "step.mf4", overwrite=True)
    savemat(d / "step.mat", {"run": {"t": t, "N": np.full(t.size, 3500.0), "p_ic": y, "wg_dc": u}})
    (d / "mdf_map.toml").write_text('[columns]\nN = "nmot"\np_ic = "pvdk"\nwg_dc = "ldtvm"\n[constants]\np_amb = 101.3\n')
    (d / "delimited_map.toml").write_text('[columns]\nt = "Time"\nN = "Engine speed"\np_ic = "Boost"\nwg_dc = "Duty"\n')
    (d / "mat_map.toml").write_text('[columns]\nt = "t"\nN = "N"\np_ic = { channel = "p_ic", unit = "kPa" }\n'
                                    'wg_dc = "wg_dc"\n')


def _write_inputs(d):
    """Write every good input the targets of ``_targets(d)`` read (besides the shipped files) into ``d``."""
    (d / "ticks.csv").write_text("t,p_ref,p_ic,N\n" + "".join(f"{0.01 * k:.2f},150,{140 + k % 5},3000\n"
                                                             for k in range(200)))
    step_csv(d / "step.csv")
    step_csv(d / "long.csv", n=800)
    bus_log(d / "log.blf", n=600)
    bus_log(d / "log.asc", n=600)
    (d / "map.toml").write_text('[columns]\nt = "t"\nwg_dc = "wg_dc"\nN = "N"\np_ic = { channel = "p_ic", unit = "kPa" }\n')
    cal = load_calibration(DATA / "default_cal.toml")
    write_learned(d / "learned.toml", cal, zero_table(cal) + 0.5)
    _write_logs(d)


def _targets(d):
    """Return {name: (good file, argv builder(input, out dir))} for every file-reading command input, files in ``d``."""
    scenario, model, cal = SCENARIOS / "duty_steps.toml", DATA / "plant.toml", DATA / "default_cal.toml"
    closed, short = SCENARIOS / "ref_steps.toml", SCENARIOS / "bench_short.toml"
    signals, learned = DATA / "ecuboost_signals.toml", d / "learned.toml"
    foreign_dbc, foreign_map = FOREIGN / "student_ecu.dbc", FOREIGN / "student_ecu_signals.toml"
    virtual = ["--interface", "virtual", "--duration", "0.05"]
    targets = {
        "identify CSV": (d / "step.csv", lambda f, o: ["identify", f, "--json", o / "id.json"]),
        "identify --channels": (d / "map.toml", lambda f, o: ["identify", d / "step.csv", "--channels", f, "--json",
                                                              o / "id.json"]),
        "replay CSV": (d / "ticks.csv", lambda f, o: ["replay", f, "-o", o / "out.csv"]),
        "replay --cal": (cal, lambda f, o: ["replay", d / "ticks.csv", "--cal", f, "-o", o / "out.csv"]),
        "replay --learned": (learned, lambda f, o: ["replay", d / "ticks.csv", "--learned", f, "-o", o / "out.csv"]),
        "sim --scenario": (scenario, lambda f, o: ["sim", "--scenario", f, "-o", o / "out.csv"]),
        "sim --model": (model, lambda f, o: ["sim", "--scenario", scenario, "--model", f, "-o", o / "out.csv"]),
        "sim --cal": (cal, lambda f, o: ["sim", "--scenario", closed, "--cal", f, "-o", o / "out.csv"]),
        "analyze CSV": (d / "long.csv", lambda f, o: ["analyze", f, "--json", o / "r.json"]),
        "analyze --model": (model, lambda f, o: ["analyze", d / "long.csv", "--model", f, "--json", o / "r.json"]),
        "analyze --cal": (cal, lambda f, o: ["analyze", d / "long.csv", "--cal", f, "--json", o / "r.json"]),
        "analyze BLF": (d / "log.blf", lambda f, o: ["analyze", f, "--json", o / "r.json"]),
        "analyze ASC": (d / "log.asc", lambda f, o: ["analyze", f, "--json", o / "r.json"]),
        "analyze --dbc": (default_dbc_path(), lambda f, o: ["analyze", d / "log.blf", "--dbc", f, "--signals", signals,
                                                            "--json", o / "r.json"]),
        "analyze --signals": (signals, lambda f, o: ["analyze", d / "log.blf", "--dbc", default_dbc_path(),
                                                     "--signals", f, "--json", o / "r.json"]),
        "bench --scenario": (short, lambda f, o: ["bench", "--scenario", f, "-o", o / "run"]),
        "bench --cal": (cal, lambda f, o: ["bench", "--scenario", short, "--cal", f, "-o", o / "run"]),
        "bench --model": (model, lambda f, o: ["bench", "--scenario", short, "--model", f, "-o", o / "run"]),
        "bench --signals": (foreign_map, lambda f, o: ["bench", "--scenario", short, "--dbc", foreign_dbc,
                                                       "--signals", f, "-o", o / "run"]),
        "bench --dbc": (foreign_dbc, lambda f, o: ["bench", "--scenario", short, "--dbc", f, "--signals", foreign_map,
                                                   "-o", o / "run"]),
        "ecu --cal": (cal, lambda f, o: ["ecu", *virtual, "--channel", "sweep-virtual", "--cal", f,
                                         "--stats", o / "s.json"]),
        "ecu --learned": (learned, lambda f, o: ["ecu", *virtual, "--channel", "sweep-virtual", "--learned", f,
                                                 "--stats", o / "s.json"]),
        "plant --scenario": (short, lambda f, o: ["plant", *virtual, "--channel", "sweep-plant", "--scenario", f,
                                                  "--stats", o / "s.json"]),
        "plant --model": (model, lambda f, o: ["plant", *virtual, "--channel", "sweep-plant", "--warmup", "0.1",
                                               "--model", f, "--stats", o / "s.json"]),
        "tune --base": (cal, lambda f, o: ["tune", "--speeds", "3000", "--no-studies", "--base", f, "-o", o / "cal.toml"]),
        "a2l --cal": (cal, lambda f, o: ["a2l", "--cal", f, "-o", o / "ecu.a2l"]),
    }
    for name, (log, cmap) in LOG_FILES.items():
        mapped = ["--channels", d / cmap] if cmap else []
        targets[f"import {name}"] = (d / log, lambda f, o, m=mapped: ["import", f, *m, "-o", o / "out.csv"])
        targets[f"channels {name}"] = (d / log, lambda f, o: ["channels", f])
    targets["channels BLF"] = (d / "log.blf", lambda f, o: ["channels", f])
    return targets


def _run_in_process(argv, capfd) -> tuple:
    """(exit code, stderr) of ``ecuboost argv`` called in this process, warnings shown as a process would show them."""
    capfd.readouterr()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("default")
        for category in (DeprecationWarning, PendingDeprecationWarning, ImportWarning, ResourceWarning):
            warnings.simplefilter("ignore", category)  # as the interpreter's default filters
        try:
            code = main([str(a) for a in argv])
        except SystemExit as stop:
            code = stop.code
        except Exception:  # what a process would print as a traceback, exit code 1
            return 1, capfd.readouterr().err + traceback.format_exc()
    shown = "".join(warnings.formatwarning(w.message, w.category, w.filename, w.lineno) for w in caught)
    return code, capfd.readouterr().err + shown


def _run_case(argv, capfd, as_process) -> tuple:
    """(exit code, stderr) of ``ecuboost argv``, as a process or in this one."""
    if as_process:
        result = run_process(argv, timeout=600)
        return result.returncode, result.stderr
    return _run_in_process(argv, capfd)


def _judge(command, code, err, out) -> tuple:
    """(kind of outcome, failure or None) of one case: a traceback, a clear or unclear error, a rejection, accepted."""
    if "Traceback" in err:
        return "tracebacks", err.strip().splitlines()[-1]
    if code == 2:
        try:
            one_line_error(command, err)
        except AssertionError:
            return "unclear errors", f"not one line: {err!r}"
        left = sorted(p.name for p in files_under(out))
        return "clear errors", f"left {left}" if left else None
    if code == 1:
        return "rejected", None
    if code != 0:
        return "other exits", f"exit {code}: {err!r}"
    temporary = [p for p in files_under(out) if p.name.startswith(".")]
    return "accepted", "temporary files left" if temporary else None


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    """The directory of the good inputs the targets read."""
    d = tmp_path_factory.mktemp("good")
    _write_inputs(d)
    return d


@pytest.mark.slow
@pytest.mark.parametrize("name", list(_targets(Path("good"))))
def test_malformed_files_give_no_traceback_and_no_partial_output(inputs, tmp_path, capfd, name):
    good, argv = _targets(inputs)[name]
    code, err = _run_in_process(argv(good, tmp_path), capfd)
    assert code == 0, (name, "the unmutated file must be accepted", err)
    counts = dict.fromkeys(("clear errors", "rejected", "accepted", "tracebacks", "unclear errors", "other exits"), 0)
    failures = []
    for seed in SEEDS:
        out = tmp_path / f"case-{seed}" / "out"
        out.mkdir(parents=True)
        bad = out.parent / good.name
        bad.write_bytes(_mutate(good.read_bytes(), random.Random(f"{name}/{seed}")))
        code, err = _run_case(argv(bad, out), capfd, seed in PROCESS_SEEDS)
        kind, failure = _judge(argv(bad, out)[0], code, err, out)
        counts[kind] += 1
        if failure:
            failures.append(f"{name} seed {seed}: {failure}")
    print(f"  {name:<28} " + ", ".join(f"{k} {v}" for k, v in counts.items()))
    assert not failures, failures
