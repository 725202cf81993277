"""Every writer of every command, pointed where nothing may be written: one line naming the path, exit 2, no file left.

Two places refuse files to root too, so the cases mean the same for every user: sysfs (creating a
file in ``/sys`` is "Permission denied" even for root, as in a read-only directory) and a path whose
parent is a regular file ("Not a directory"). Outputs are checked before the work, so a command
with several outputs writes none of them when one cannot be written.
"""

import os
from pathlib import Path

import pytest

from faults import SCENARIOS, files_under, one_line_error, run_main, step_csv

SYS = Path("/sys")
SHORT = str(SCENARIOS / "bench_short.toml")
DUTY = str(SCENARIOS / "duty_steps.toml")
CAL = str(SCENARIOS.parent / "default_cal.toml")
VIRTUAL = ["--interface", "virtual", "--duration", "0.05"]

WRITERS = [
    # (id, argv; {bad} is the path that cannot be written, {o} an output directory that can, {d} the inputs)
    ("sim -o", ["sim", "--scenario", DUTY, "-o", "{bad}/run.csv"]),
    ("sim --plot", ["sim", "--scenario", DUTY, "-o", "{o}/run.csv", "--plot", "{bad}/run.png"]),
    ("replay -o", ["replay", "{d}/ticks.csv", "-o", "{bad}/out.csv"]),
    ("replay --cal-out", ["replay", "{d}/ticks.csv", "-o", "{o}/out.csv", "--cal-out", "{bad}/cal.toml"]),
    ("replay --learned", ["replay", "{d}/ticks.csv", "-o", "{o}/out.csv", "--learned", "{bad}/learned.toml"]),
    ("import -o", ["import", "{d}/step.csv", "-o", "{bad}/out.csv"]),
    ("identify --json", ["identify", "{d}/step.csv", "--json", "{bad}/id.json"]),
    ("analyze --json", ["analyze", "{d}/step.csv", "--json", "{bad}/report.json"]),
    ("analyze --report", ["analyze", "{d}/step.csv", "--json", "{o}/report.json", "--report", "{bad}/report"]),
    ("analyze --model-out", ["analyze", "{d}/step.csv", "--model-out", "{bad}/model.toml"]),
    ("analyze --cal-out", ["analyze", "{d}/step.csv", "--cal", CAL, "--cal-out", "{bad}/cal.toml"]),
    ("bench -o", ["bench", "--scenario", SHORT, "-o", "{bad}/run"]),
    ("bench --cal-out", ["bench", "--scenario", SHORT, "-o", "{o}/run", "--cal-out", "{bad}/cal.toml"]),
    ("demo -o", ["demo", "--scenario", SHORT, "-o", "{bad}/run"]),
    ("ecu --log", ["ecu", *VIRTUAL, "--channel", "outputs-ecu", "--log", "{bad}/ecu.blf"]),
    ("ecu --stats", ["ecu", *VIRTUAL, "--channel", "outputs-ecu", "--log", "{o}/ecu.blf", "--stats", "{bad}/s.json"]),
    ("ecu --xcp-cal-out", ["ecu", *VIRTUAL, "--channel", "outputs-ecu", "--xcp", "--xcp-cal-out", "{bad}/cal.toml"]),
    ("ecu --learned", ["ecu", *VIRTUAL, "--channel", "outputs-ecu", "--learned", "{bad}/learned.toml"]),
    ("plant --log", ["plant", *VIRTUAL, "--channel", "outputs-plant", "--warmup", "0.1", "--log", "{bad}/p.blf"]),
    ("plant --stats", ["plant", *VIRTUAL, "--channel", "outputs-plant", "--warmup", "0.1", "--log", "{o}/p.blf",
                       "--stats", "{bad}/s.json"]),
    ("tune -o", ["tune", "--speeds", "3000", "--no-studies", "-o", "{bad}/cal.toml", "--report", "{o}/report"]),
    ("tune --report", ["tune", "--speeds", "3000", "--no-studies", "-o", "{o}/cal.toml", "--report", "{bad}/report"]),
    ("a2l -o", ["a2l", "-o", "{bad}/ecu.a2l"]),
]
PLACES = {"in /sys": (lambda inputs: SYS, ("permission denied", "operation not permitted")),
          "under a regular file": (lambda inputs: inputs / "regular", ("not a directory",))}
"""Where nothing may be written -> the reasons the line may give (a file in /sys: EACCES; a directory: EPERM)."""


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    """The input files (module scope: written once) and a regular file to write under."""
    d = tmp_path_factory.mktemp("inputs")
    step_csv(d / "step.csv")
    (d / "ticks.csv").write_text("t,p_ref,p_ic,N\n" + "".join(f"{0.01 * k:.2f},150,140,3000\n" for k in range(50)))
    (d / "regular").write_text("a regular file\n")
    return d


@pytest.mark.skipif(not (SYS / "class").is_dir(), reason="no sysfs here")
@pytest.mark.parametrize("place", list(PLACES))
@pytest.mark.parametrize("name, argv", WRITERS, ids=[w[0] for w in WRITERS])
def test_an_output_that_cannot_be_written_is_one_line_and_leaves_nothing(name, argv, place, inputs, tmp_path, capsys):
    bad_dir, reason = PLACES[place]
    bad = bad_dir(inputs)
    out = tmp_path / "out"
    out.mkdir()
    before, in_sys = files_under(inputs) | files_under(out), set(os.listdir(SYS))
    args = [a.format(bad=bad, o=out, d=inputs) for a in argv]
    target = next(a for a in args if a.startswith(str(bad)))
    code, _, err = run_main(capsys, args)
    assert code == 2, err
    line = one_line_error(args[0], err)
    assert target in line or str(Path(target).parent) in line, line
    assert any(words in line.lower() for words in reason), line
    assert files_under(inputs) | files_under(out) == before  # no output written, no temporary file left
    assert set(os.listdir(SYS)) == in_sys
