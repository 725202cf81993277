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


def test_a_signal_a_parser_turned_into_a_data_error_is_reported_as_the_interrupt(monkeypatch, capsys):
    import signal
    import sys as system
    import types

    from ecuboost import cli, command
    from ecuboost.errors import DataFormatError

    def run(args):
        """Raise the interrupt inside a 'parser' that reports it as unreadable data, as a C reader can."""
        try:
            command._interrupt(signal.SIGINT, None)
        except BaseException:
            raise DataFormatError("run.csv: unreadable numeric data") from None

    fake = types.ModuleType("ecuboost.cli.fakeparse")
    fake.add_arguments, fake.run = lambda parser: None, run
    monkeypatch.setitem(system.modules, "ecuboost.cli.fakeparse", fake)
    monkeypatch.setitem(cli.COMMANDS, "fakeparse", "a parser that swallows signals")
    assert cli.main(["fakeparse"]) == 130
    assert capsys.readouterr().err.strip() == "ecuboost fakeparse: interrupted by SIGINT"

    def bad_data(args):
        """A plain data error, no signal."""
        raise DataFormatError("run.csv: unreadable numeric data")

    fake.run = bad_data  # the next command starts with no interrupt on record
    assert cli.main(["fakeparse"]) == 2
