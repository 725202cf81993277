"""Fault injection: every bad input or failing output is one line naming the file and position, exit 2, nothing partial.

The table below runs each command in this process (an uncaught exception fails the test); the
full-disk case runs a process with RLIMIT_FSIZE; ``tests/test_faults_outputs.py`` points every writer of every
command where nothing may be written. ``tests/test_faults_sweep.py`` (marker ``slow``)
throws a seeded sweep of malformed files at every file-reading command.
"""

import shutil

import numpy as np
import pytest
from asammdf import MDF, Signal

from ecuboost.can.database import default_dbc_path
from ecuboost.can.log import read_log

from faults import SCENARIOS, bus_log, files_under, one_line_error, run_main, run_process, step_csv

SIGNALS = default_dbc_path().parent / "ecuboost_signals.toml"


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    """Good and bad input files shared by the table (module scope: written once)."""
    d = tmp_path_factory.mktemp("inputs")
    step_csv(d / "step.csv")
    (d / "ticks.csv").write_text("t,p_ref,p_ic,N\n" + "".join(f"{0.01 * k:.2f},150,140,3000\n" for k in range(50)))
    bus_log(d / "good.blf")
    bus_log(d / "good.asc")
    blf = (d / "good.blf").read_bytes()
    (d / "truncated.blf").write_bytes(blf[: int(0.95 * len(blf))])
    corrupt = bytearray(blf)
    corrupt[400:440] = bytes(40)
    (d / "corrupt.blf").write_bytes(bytes(corrupt))
    asc = (d / "good.asc").read_text().splitlines()
    (d / "truncated.asc").write_text("\n".join(asc[: len(asc) // 2]) + "\n")
    (d / "badline.asc").write_text("\n".join(asc[:40] + [" 0.400000 1  110  Rx   d 8 ZZ 00 00 00 00 00 00 00"]
                                             + asc[40:]) + "\n")
    (d / "empty.csv").write_text("")
    (d / "binary.csv").write_bytes(b"\xff\xfe\x00\x81binary")
    (d / "backwards.csv").write_text("t,wg_dc,p_ic,N\n0.0,30,150,3000\n0.1,30,150,3000\n0.1,30,150,3000\n")
    (d / "badcell.csv").write_text("t,p_ref,p_ic,N\n0.0,150,140,3000\n0.01,150,abc,3000\n0.02,150,140,3000\n")
    (d / "bad.toml").write_text("[pid\nKp = 1\n")
    mdf = MDF(version="4.10")
    t = np.arange(0.0, 4.0, 0.01)
    mdf.append([Signal(150.0 + t, t, name="pvdk", unit="kPa")])
    mdf.save(d / "good.mf4", overwrite=True)
    mf4 = (d / "good.mf4").read_bytes()
    (d / "truncated.mf4").write_bytes(mf4[: len(mf4) // 2])
    at = mf4.index(b"##FH")
    (d / "zeroed.mf4").write_bytes(mf4[:at] + bytes(4) + mf4[at + 4:])  # asammdf logs an ERROR line of its own
    (d / "adir").mkdir()
    return d


CASES = [
    # (id, argv with {d} for the input dir and {o} for the output dir, words the one line must contain)
    ("identify a directory", ["identify", "{d}/adir"], ["adir", "is a directory"]),
    ("identify a missing file", ["identify", "{d}/absent.csv"], ["absent.csv", "no such file"]),
    ("identify an empty file", ["identify", "{d}/empty.csv"], ["empty.csv", "empty file"]),
    ("identify a binary file", ["identify", "{d}/binary.csv"], ["binary.csv", "byte offset 0"]),
    ("identify time not increasing", ["identify", "{d}/backwards.csv"],
     ["backwards.csv", "line 4", "column 't'", "time 0.1 s does not increase"]),
    ("replay an unreadable cell", ["replay", "{d}/badcell.csv", "-o", "{o}/out.csv"],
     ["badcell.csv", "line 3", "p_ic", "abc"]),
    ("replay a broken calibration", ["replay", "{d}/badcell.csv", "--cal", "{d}/bad.toml", "-o", "{o}/out.csv"],
     ["bad.toml", "not valid TOML"]),
    ("sim a scenario directory", ["sim", "--scenario", "{d}/adir", "-o", "{o}/out.csv"], ["adir", "is a directory"]),
    ("analyze a directory", ["analyze", "{d}/adir"], ["adir", "is a directory"]),
    ("bench a broken model", ["bench", "--scenario", "bench_short", "--model", "{d}/bad.toml", "-o", "{o}/run"],
     ["bad.toml", "not valid TOML"]),
    ("analyze a truncated BLF", ["analyze", "{d}/truncated.blf"],
     ["truncated.blf", "truncated BLF", "bytes", "read", "frames"]),
    ("analyze a corrupt BLF", ["analyze", "{d}/corrupt.blf"], ["corrupt.blf", "corrupt BLF", "byte", "read"]),
    ("analyze a truncated ASC", ["analyze", "{d}/truncated.asc"],
     ["truncated.asc", "truncated ASC", "End TriggerBlock", "read", "frames"]),
    ("analyze an ASC with a bad frame", ["analyze", "{d}/badline.asc"], ["badline.asc", "line 41", "read 3"]),
    ("replay output is a directory", ["replay", "{d}/ticks.csv", "-o", "{d}/adir"], ["adir"]),
]


@pytest.mark.parametrize("name, argv, words", CASES, ids=[c[0] for c in CASES])
def test_bad_input_or_output_is_one_line_naming_the_file(name, argv, words, inputs, tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    before = files_under(inputs) | files_under(out)
    args = [a.format(d=inputs, o=out) for a in argv]
    code, _, err = run_main(capsys, args)
    assert code == 2, err
    line = one_line_error(args[0], err)
    for word in words:
        assert word.lower() in line.lower(), line
    assert files_under(inputs) | files_under(out) == before  # nothing partial, no temporary file left


def test_good_inputs_of_the_table_are_accepted(inputs, tmp_path, capsys):
    """The table's errors come from the faults: the good files they were made from read completely."""
    assert len(read_log(inputs / "good.blf")) == len(read_log(inputs / "good.asc")) == 800
    assert run_main(capsys, ["replay", inputs / "ticks.csv", "-o", tmp_path / "r.csv"])[0] == 0
    code, out, err = run_main(capsys, ["identify", inputs / "step.csv", "--json", tmp_path / "id.json"])
    assert code == 0 and (tmp_path / "id.json").is_file(), err


def test_a_full_disk_leaves_no_partial_file(tmp_path):
    """RLIMIT_FSIZE (``ulimit -f``) makes a write fail with EFBIG, as a full disk does."""
    warm = run_process(["sim", "--scenario", SCENARIOS / "duty_steps.toml", "-o", tmp_path / "warm" / "out.csv"])
    assert warm.returncode == 0, warm.stderr  # the compiled code is cached: the limit then hits the output only
    shutil.rmtree(tmp_path / "warm")
    result = run_process(["sim", "--scenario", SCENARIOS / "duty_steps.toml", "-o", tmp_path / "out.csv"],
                         limit_file_bytes=16384)
    assert result.returncode == 2, result.stderr
    line = one_line_error("sim", result.stderr)
    assert "out.csv" in line and "File too large" in line
    assert files_under(tmp_path) == set()


def test_quoted_numbers_are_numbers(tmp_path, capsys):
    lines = step_csv(tmp_path / "plain.csv").read_text().splitlines()
    quoted = tmp_path / "quoted.csv"
    quoted.write_text("\n".join([lines[0]] + [",".join(f'"{c}"' for c in row.split(",")) for row in lines[1:]]) + "\n")
    assert run_main(capsys, ["identify", tmp_path / "plain.csv", "--json", tmp_path / "plain.json"])[0] == 0
    assert run_main(capsys, ["identify", quoted, "--json", tmp_path / "quoted.json"])[0] == 0
    assert (tmp_path / "quoted.json").read_text() == (tmp_path / "plain.json").read_text()


def test_a_one_row_file_is_rejected_with_the_reason(tmp_path, capsys):
    path = tmp_path / "one.csv"
    path.write_text("t,wg_dc,p_ic,N\n0,30,150,3000\n")
    code, out, err = run_main(capsys, ["identify", path])
    assert code == 1 and not err
    assert out.strip() == f"rejected: {path}: 1 sample(s): a duty step needs samples before and after it"


def test_a_library_message_quoting_damaged_bytes_stays_one_line(inputs, tmp_path, capsys):
    """A DBC damaged with bytes that are line breaks once decoded (FS): cantools quotes them, the line escapes them."""
    dbc = default_dbc_path().read_bytes()
    at = dbc.index(b'BA_ "GenMsgCycleTime" BO_') + 22
    bad = tmp_path / "damaged.dbc"
    bad.write_bytes(dbc[:at] + b"\xb4\xeb&\x85w\x1c\xaa\x07" + dbc[at:])
    code, _, err = run_main(capsys, ["analyze", inputs / "good.blf", "--dbc", bad, "--signals", SIGNALS])
    assert code == 2, err
    line = one_line_error("analyze", err)
    assert "damaged.dbc" in line and "cannot load DBC" in line and "\\x1c" in line, line


@pytest.mark.parametrize("name", ["truncated.mf4", "zeroed.mf4"])
def test_a_damaged_mdf_is_one_line_without_asammdf_noise(name, inputs, tmp_path):
    """asammdf's half-built object fails in its __del__, and it logs to stderr; as a process, still one line."""
    result = run_process(["import", inputs / name, "-o", tmp_path / "out.csv"])
    assert result.returncode == 2, result.stderr
    assert f"{name}: not a readable MDF file" in one_line_error("import", result.stderr)
    assert files_under(tmp_path) == set()
