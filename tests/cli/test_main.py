"""The `robogpt` command registers every sub-command, and each one answers --help."""

from __future__ import annotations

import pytest
from typer.testing import CliRunner

from robogpt_cli.main import app

COMMANDS = ["up", "down", "status", "demo", "worker", "eval", "plan", "replan", "sim", "perception", "data", "train"]


def test_top_level_lists_every_command():
    result = CliRunner().invoke(app, ["--help"])
    assert result.exit_code == 0
    for name in COMMANDS:
        assert f" {name} " in result.output, name


@pytest.mark.parametrize("name", COMMANDS)
def test_each_command_has_help(name):
    result = CliRunner().invoke(app, [name, "--help"])
    assert result.exit_code == 0 and "Usage" in result.output


def test_status_without_a_stack_exits_1(tmp_path, monkeypatch):
    monkeypatch.setenv("ROBOGPT_HOME", str(tmp_path))
    result = CliRunner().invoke(app, ["status", "--json"])
    assert result.exit_code == 1 and '"running": false' in result.output


@pytest.mark.parametrize(
    "argv",
    [["eval", "episodes"], ["eval", "export"], ["plan", "eval"], ["replan", "eval"], ["sim", "replay"], ["perception", "eval"],
     ["data", "build"], ["train", "planner"], ["train", "perception"], ["episode", "video"]],
)
def test_issue_commands_exist(argv):
    result = CliRunner().invoke(app, [*argv, "--help"])
    assert result.exit_code == 0, result.output
