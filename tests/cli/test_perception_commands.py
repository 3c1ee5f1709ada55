"""`robogpt perception eval` and `robogpt train perception`: the figures, and which floor plans and
appearance seeds they came from (text and --json)."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("torch", reason="the learned backend needs the `learned` extra (torch)")
pytest.importorskip("robogpt_simulator", reason="frames come from the built-in simulator")

from robogpt_cli.main import app
from robogpt_simulator.appearance import appearance_seed
from typer.testing import CliRunner

KEYS = {"miou", "per_class_iou", "instance_ap50", "per_class_ap50", "depth_abs_rel", "depth_delta_1_25",
        "floor_plans", "appearance_seeds", "frames"}


def _json(output: str) -> dict:
    return json.loads(output[output.index("{"):])


def test_perception_eval_reports_figures_seeds_and_floor_plans():
    result = CliRunner().invoke(app, ["perception", "eval", "--json", "--max-worlds", "2", "--views", "1"])
    assert result.exit_code == 0, result.output
    report = _json(result.output)
    assert KEYS <= set(report) and report["frames"] == 2
    assert report["floor_plans"] == ["FloorPlan220"]  # the first unseen_test worlds
    assert report["appearance_seeds"] == {"FloorPlan220": [appearance_seed("eval", 0), appearance_seed("eval", 1)]}
    flat = _json(CliRunner().invoke(app, ["perception", "eval", "--json", "--max-worlds", "2", "--views", "1",
                                          "--appearance", "flat"]).output)
    assert flat["appearance_seeds"] == {"FloorPlan220": [None]}
    assert flat["miou"] > report["miou"]  # the shipped flat-colour net
    table = CliRunner().invoke(app, ["perception", "eval", "--max-worlds", "1", "--views", "1"])
    assert table.exit_code == 0, table.output
    for words in ("mIoU", "AP@0.5", "δ<1.25", "abs-rel", "FloorPlan220", str(appearance_seed("eval", 0))):
        assert words in table.output, words


def test_train_perception_writes_calibrated_weights(tmp_path):
    out = tmp_path / "w"
    result = CliRunner().invoke(app, [
        "train", "perception", "--out", str(out), "--max-worlds", "2", "--views", "1", "--epochs", "1",
        "--threads", "1", "--checkpoint", str(tmp_path / "ck.pt"), "--eval-views", "1",
        "--eval-worlds-per-plan", "1"])
    assert result.exit_code == 0, result.output
    card = json.loads((out / "card.json").read_text())
    assert card["config"]["appearance"] == "textured" and card["steps"] == 1
    assert set(card["calibration"]["floor_plans"]) == {"FloorPlan5", "FloorPlan210", "FloorPlan305", "FloorPlan420"}
    assert set(card["eval"]["floor_plans"]) == {"FloorPlan30", "FloorPlan220", "FloorPlan310", "FloorPlan430"}
    assert card["eval"]["confirm"]["confirm_pixels"] == card["calibration"]["confirm_pixels"]
    assert (tmp_path / "ck.pt").exists()
