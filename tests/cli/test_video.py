"""`robogpt episode video` and what `robogpt eval episodes` gained with it: a docstring, --max-steps,
--max-failures, --seed (recorded in each row, a rerun under others refused), --videos, the running SR."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import pytest
from typer.testing import CliRunner

from robogpt_cli.main import app

ABLATION = "gt-perception+reference-plans"


def frames_of(path: Path) -> int:
    if path.suffix == ".gif":
        ok, animation = cv2.imreadanimation(str(path))
        assert ok, path
        return len(animation.frames)
    capture, n = cv2.VideoCapture(str(path)), 0
    while capture.read()[0]:
        n += 1
    return n


def test_eval_help_lists_episodes_with_its_line():
    result = CliRunner().invoke(app, ["eval", "--help"])
    assert result.exit_code == 0
    line = next(ln for ln in result.output.splitlines() if " episodes " in ln)
    assert "Run the agent on ALFRED episodes" in line
    result = CliRunner().invoke(app, ["eval", "episodes", "--help"])
    for flag in ("--max-steps", "--max-failures", "--seed", "--videos"):
        assert flag in result.output, flag


def test_episode_video_has_help_and_checks_its_format():
    result = CliRunner().invoke(app, ["episode", "video", "--help"])
    assert result.exit_code == 0 and "--gif" in result.output and "--api-token" in result.output
    result = CliRunner().invoke(app, ["episode", "video", "x", "--gif", "-o", "x.mp4"])
    assert result.exit_code == 2


def test_check_rows_compares_the_limits_and_the_seed():
    from robogpt_cli.evaluation import StaleResults, ablation_options, check_rows, run_limits

    options = {**ablation_options("full"), "max_steps": 20, "max_failures": 10, "seed": 0}
    rows = [{"key": "a", "ablation": "full", "options": options}]
    check_rows(rows, ["full"], run_limits(max_steps=20))
    for other in ({"max_steps": 21}, {}, {"max_steps": 20, "seed": 3}, {"max_steps": 20, "max_failures": 2}):
        with pytest.raises(StaleResults, match="use another --out"):
            check_rows(rows, ["full"], run_limits(**other))
    older = [{"key": "a", "ablation": "full", "options": ablation_options("full")}]  # no limits: the defaults
    check_rows(older, ["full"])
    with pytest.raises(StaleResults):
        check_rows(older, ["full"], run_limits(seed=1))


def test_running_sr_and_video_names():
    from robogpt_cli.evaluation import RunningSR
    from robogpt_cli.video import route, video_name, wanted

    sr = RunningSR()
    assert sr.text() == "SR -"
    for ok in (True, False, True):
        sr.add({"ablation": "full", "metrics": {"success": ok}})
    assert sr.text() == "SR 66.7% (2/3)"
    sr.add({"ablation": "no-replan", "metrics": None})
    assert sr.text() == "SR full 67% (2/3) · no-replan 0% (0/1)"
    row = {"key": "valid_seen/pick-X-323/trial_T1/ann_0", "ablation": ABLATION, "task": {}, "steps": [],
           "metrics": {"success": True}}
    assert video_name(row) == f"valid_seen_pick-X-323_trial_T1_ann_0__{ABLATION}.mp4"
    assert wanted(row, "all") and not wanted(row, "failures") and not wanted({**row, "not_run": True}, "all")
    assert route("run1/4", "gif") == "/evaluations/run1/episodes/4/video.gif"
    assert route("abc_1-2", "mp4") == "/episodes/abc_1-2/video.mp4"


def test_eval_episodes_limits_reach_the_rows_and_videos_are_written(tmp_path):
    """One short episode (reference plan, gt perception, 12 steps at most): its row records the limits,
    its video has the reset and one frame per step; a rerun with another --max-steps is refused; the
    video command renders the same row as a GIF."""
    out = tmp_path / "ev"
    argv = ["eval", "episodes", "--split", "valid_seen", "--limit", "1", "--annotations", "first",
            "--ablation", ABLATION, "--max-steps", "12", "--max-failures", "5", "--seed", "0",
            "--videos", "all", "--out", str(out), "--json"]
    result = CliRunner().invoke(app, argv)
    assert result.exit_code == 0, result.output
    rows = [json.loads(line) for line in (out / "results.jsonl").read_text().splitlines()]
    assert len(rows) == 1 and rows[0]["ablation"] == ABLATION
    assert {k: rows[0]["options"][k] for k in ("max_steps", "max_failures", "seed")} == \
        {"max_steps": 12, "max_failures": 5, "seed": 0}
    steps = len(rows[0]["steps"])
    assert 0 < steps <= 12
    videos = list((out / "videos").glob("*.mp4"))
    assert [v.name for v in videos] == [f"{rows[0]['key'].replace('/', '_')}__{ABLATION}.mp4"]
    assert frames_of(videos[0]) == steps + 1
    assert "limits max_steps 12, max_failures 5, seed 0" in (out / "table.md").read_text()

    again = CliRunner().invoke(app, [*argv[:10], "--max-steps", "13", "--out", str(out)])
    assert again.exit_code == 2 and "another --out" in again.output

    gif = tmp_path / "row.gif"
    result = CliRunner().invoke(app, ["episode", "video", "0", "--results", str(out), "-o", str(gif)])
    assert result.exit_code == 0, result.output
    assert frames_of(gif) == steps + 1
    result = CliRunner().invoke(app, ["episode", "video", "7", "--results", str(out)])
    assert result.exit_code == 1
