"""Tests of the ecuboost command-line dispatcher."""

import subprocess
import sys

from ecuboost.cli import COMMANDS, main


def test_overview_lists_every_command(capsys):
    assert main(["--help"]) == 0
    text = capsys.readouterr().out
    for name in COMMANDS:
        assert name in text


def test_no_arguments_prints_usage_and_fails(capsys):
    assert main([]) == 2
    assert "usage: ecuboost COMMAND" in capsys.readouterr().out


def test_unknown_command_is_named(capsys):
    assert main(["frobnicate"]) == 2
    assert "unknown command 'frobnicate'" in capsys.readouterr().err


def test_console_script_module_runs():
    result = subprocess.run([sys.executable, "-m", "ecuboost", "--help"], capture_output=True, text=True)
    assert result.returncode == 0 and "replay" in result.stdout
