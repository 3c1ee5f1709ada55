"""`robogpt --version`, and the progress bars of `robogpt plan eval` / `robogpt replan eval` (on
stderr, only on a terminal: stdout keeps the table or the JSON)."""

from __future__ import annotations

import io
import json
from importlib.metadata import version
from pathlib import Path

from rich.console import Console
from typer.testing import CliRunner

from robogpt_cli.commands import plan, replan
from robogpt_cli.main import PACKAGES, app

ROOT = Path(__file__).resolve().parents[2]
PLAN_EXAMPLES = ROOT / "tests/planner/data/plan_examples.jsonl"
runner = CliRunner()


def test_version_prints_the_cli_and_every_service_package():
    r = runner.invoke(app, ["--version"])
    assert r.exit_code == 0, r.output
    lines = r.output.splitlines()
    assert lines[0] == f"robogpt {version('robogpt-cli')}"
    assert [line.split()[0] for line in lines[1:]] == [p for p in PACKAGES if p != "robogpt-cli"]
    for line in lines[1:]:
        name, found = line.split(maxsplit=1)
        assert found == version(name)


def test_version_runs_no_command_and_help_lists_it():
    assert "--version" in runner.invoke(app, ["--help"]).output
    r = runner.invoke(app, ["--version", "status"])  # eager: prints and exits before the command
    assert r.exit_code == 0 and r.output.startswith("robogpt ")


def terminal() -> tuple[Console, io.StringIO]:
    out = io.StringIO()
    return Console(file=out, force_terminal=True, width=120), out


def test_eval_progress_counts_up_to_the_total():
    bar_console, out = terminal()
    with plan.eval_progress("planning 3 instructions", 3, bar_console) as progress:
        for done in range(1, 4):
            progress(done, 3)
    assert "planning 3 instructions" in out.getvalue() and "3/3" in out.getvalue()


def test_no_bar_off_a_terminal():
    out = io.StringIO()
    with plan.eval_progress("planning", 2, Console(file=out)) as progress:
        progress(1, 2)
        progress(2, 2)
    assert out.getvalue() == ""


def test_plan_eval_shows_a_bar_and_keeps_stdout_json(monkeypatch):
    bar_console, out = terminal()
    monkeypatch.setattr(plan, "progress_console", bar_console)
    r = runner.invoke(plan.app, ["eval", str(PLAN_EXAMPLES), "--backend", "template", "--json"])
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["n"] == 24
    assert "planning 24 instructions" in out.getvalue() and "24/24" in out.getvalue()


def test_replan_eval_shows_a_bar_and_keeps_stdout_json(monkeypatch, tmp_path):
    cases = tmp_path / "cases.jsonl"
    cases.write_text('{"target": "couch", "inventory": ["Sofa", "Bed"], "expected": "Sofa"}\n'
                     '{"target": "Fork", "inventory": ["Pencil"], "expected": null}\n')
    bar_console, out = terminal()
    monkeypatch.setattr(replan, "progress_console", bar_console)
    r = runner.invoke(replan.app, ["eval", str(cases), "--json"])
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["n"] == 2
    assert "re-planning 2 cases" in out.getvalue() and "2/2" in out.getvalue()
