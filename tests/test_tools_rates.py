"""tools/rates.py in its --quick form: scores short hidden-effect records and prints the rates table."""

import subprocess
import sys
from pathlib import Path

TOOL = Path(__file__).resolve().parent.parent / "tools" / "rates.py"


def test_rates_tool_prints_a_table_per_generator_length_and_effect():
    result = subprocess.run([sys.executable, str(TOOL), "--quick", "--generator", "generate", "--length", "6", "8"],
                            capture_output=True, text=True, timeout=900)
    assert result.returncode == 0, result.stderr[-3000:]
    lines = result.stdout.strip().splitlines()
    assert lines[0].split()[:4] == ["generator", "length", "records", "clean"]
    rows = [line.split() for line in lines[1:-1]]
    assert rows and all(row[:2] == ["generate", "5-18"] and row[3:5] == ["3", "1"] for row in rows)
    assert lines[-1].startswith("all: 3 records, detected ")
