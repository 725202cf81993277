"""The README's "Your engine" example runs end to end: log -> fit -> analyze -> tune -> calibration -> bench."""

import re
import shlex
import shutil
from pathlib import Path

from ecuboost.calibration import load_calibration
from ecuboost.cli import main
from ecuboost.plant import load_plant_parameters

ROOT = Path(__file__).resolve().parent.parent


def example_commands():
    """The ecuboost command lines of the sh block under '## Your engine', as argument lists."""
    text = (ROOT / "README.md").read_text()
    section = text[text.index("## Your engine"):]
    block = re.search(r"```sh\n(.*?)```", section, re.S).group(1)
    return [shlex.split(line)[1:] for line in block.splitlines() if line.startswith(".venv/bin/ecuboost ")]


def test_your_engine_example_runs(tmp_path, monkeypatch):
    commands = example_commands()
    assert [c[0] for c in commands] == ["fit", "analyze", "tune", "bench"]
    for relative in ("tests/data/fit/pull.csv", "src/ecuboost/data/scenarios/bench_short.toml"):
        (tmp_path / relative).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(ROOT / relative, tmp_path / relative)
    monkeypatch.chdir(tmp_path)
    for argv in commands:
        assert main(argv) == 0, argv
    plant = load_plant_parameters(tmp_path / "my_engine.toml")
    assert plant["actuator.position_p0_kPa"] != load_plant_parameters()["actuator.position_p0_kPa"]
    load_calibration(tmp_path / "my_cal.toml")
    assert any((tmp_path / "my_run").iterdir())
