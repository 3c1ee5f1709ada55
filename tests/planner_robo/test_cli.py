"""`robogpt data build` and `robogpt train planner` end to end, on a few examples."""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from robogpt_cli.commands import data, train

ROOT = Path(__file__).resolve().parents[2]


def test_data_build_then_train_planner(tmp_path: Path) -> None:
    runner = CliRunner()
    out, card = tmp_path / "build", tmp_path / "README.md"
    r = runner.invoke(data.app, ["build", "--alfred", str(ROOT / "data/alfred/alfred_train.jsonl.zst"), "--out", str(out),
                                 "--card", str(card), "--scale", "0.0005", "--limit-alfred", "4"])
    assert r.exit_code == 0, r.output
    rows = (out / "planning.jsonl").read_text().splitlines()
    assert len(rows) == 8 + 16 and "Counts per category" in card.read_text()
    r = runner.invoke(train.app, ["planner", "--data", str(out / "planning.jsonl"), "--cache", str(tmp_path / "c"),
                                  "--out", str(tmp_path / "w"), "--work", str(tmp_path / "work"), "--max-steps", "2",
                                  "--batch-size", "4"])
    assert r.exit_code == 0, r.output
    meta = json.loads((tmp_path / "w/planner.json").read_text())
    assert meta["steps"] == 2 and (tmp_path / "w/planner.safetensors").exists()


def test_train_planner_without_data_is_a_clear_error(tmp_path: Path) -> None:
    r = CliRunner().invoke(train.app, ["planner", "--data", str(tmp_path / "none.jsonl")])
    assert r.exit_code != 0 and "robogpt data build" in r.output
