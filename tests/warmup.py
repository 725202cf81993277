"""Compile the kernels most tests share (plant, controller, open- and closed-loop runs) into numba's disk cache."""

import contextlib
import io
import tempfile
from importlib import resources
from pathlib import Path

from ecuboost.cli import main

SCENARIOS = resources.files("ecuboost") / "data" / "scenarios"


def compile_kernels():
    """Run one closed-loop and one open-loop simulation quietly in a temporary folder; a failure stops the session."""
    with tempfile.TemporaryDirectory() as folder, contextlib.redirect_stdout(io.StringIO()):
        for scenario in ("bench_short.toml", "duty_steps_2500.toml"):
            status = main(["sim", "--scenario", str(SCENARIOS / scenario), "-o", str(Path(folder) / "out.csv")])
            if status:
                raise RuntimeError(f"warm-up simulation of {scenario} failed with exit code {status}")
