"""The package layers of pyproject.toml's import-linter contracts hold (docs/architecture.md)."""

import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_import_contracts_are_kept():
    lint = shutil.which("lint-imports", path=str(Path(sys.executable).parent)) or shutil.which("lint-imports")
    assert lint, "import-linter is a test dependency"
    result = subprocess.run([lint, "--no-cache"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-2000:]
    assert "0 broken" in result.stdout


def test_docs_show_the_current_package_graph():
    drawn = subprocess.run([sys.executable, str(ROOT / "tools" / "package_graph.py")], capture_output=True,
                           text=True, timeout=300, check=True).stdout
    assert drawn.startswith("flowchart TD") and "-->" in drawn
    assert drawn in (ROOT / "docs" / "architecture.md").read_text(), "rerun tools/package_graph.py into the docs"
