"""`robogpt replan eval` / `sweep` through typer's runner (the sub-app the lead registers)."""

from __future__ import annotations

import pytest
import json

from typer.testing import CliRunner

from robogpt_cli.commands.replan import app
from tests.replan.conftest import DATA

runner = CliRunner()


@pytest.mark.usefixtures("service")  # the model, loaded once
def test_eval_json_on_the_dev_set():
    r = runner.invoke(app, ["eval", str(DATA / "replan_cases_dev.jsonl"), "--json"])
    assert r.exit_code == 0, r.output
    out = json.loads(r.output)
    assert set(out) == {"accuracy", "n", "precision", "abstain_recall"} and out["n"] == 234
    assert out["accuracy"] >= 0.9 and out["precision"] >= 0.95


@pytest.mark.usefixtures("service")
def test_calibrate_reports_the_held_out_folds():
    r = runner.invoke(app, ["calibrate", str(DATA / "replan_cases_dev.jsonl"), "--json", "--folds", "4"])
    assert r.exit_code == 0, r.output
    out = json.loads(r.output)
    assert out["held_out"]["n"] == 234 and len(out["fold_thresholds"]) == 4 and "functional" in out["by_kind"]


@pytest.mark.usefixtures("service")
def test_eval_table_and_threshold(tmp_path):
    f = tmp_path / "cases.jsonl"
    f.write_text('{"target": "couch", "inventory": ["Sofa", "Bed"], "expected": "Sofa"}\n'
                 '{"target": "banana", "inventory": ["Pencil"], "expected": null, "acceptable": []}\n')
    r = runner.invoke(app, ["eval", str(f)])
    assert r.exit_code == 0 and "100.0%" in r.output, r.output
    r = runner.invoke(app, ["eval", str(f), "--json", "--threshold", "0.0"])
    assert json.loads(r.output) == {"accuracy": 0.5, "n": 2, "precision": 0.5, "abstain_recall": 0.0}


@pytest.mark.usefixtures("service")  # the model, loaded once
def test_sweep_raw_is_worse_than_lexicon():
    rows = {}
    for rep in ("lexicon", "raw"):
        r = runner.invoke(app, ["sweep", str(DATA / "replan_dev.jsonl"), "--representation", rep, "--json"])
        assert r.exit_code == 0, r.output
        rows[rep] = {row["threshold"]: row for row in json.loads(r.output)}
    assert rows["lexicon"][0.85]["accuracy"] > rows["raw"][0.7]["accuracy"] + 0.3


def test_bad_files_exit_2(tmp_path):
    bad = tmp_path / "bad.jsonl"
    bad.write_text('{"target": "couch"}\n')
    r = runner.invoke(app, ["eval", str(bad)])
    assert r.exit_code == 2 and "bad.jsonl:1" in r.output
    assert runner.invoke(app, ["eval", str(tmp_path / "missing.jsonl")]).exit_code == 2
    assert runner.invoke(app, ["eval", str(DATA / "replan_dev.jsonl"), "--threshold", "2"]).exit_code == 2
    assert runner.invoke(app, ["eval", str(DATA / "replan_dev.jsonl"), "--strategy", "oracle"]).exit_code == 2


@pytest.mark.usefixtures("service")  # the model, loaded once
def test_eval_llm_strategy_against_a_fake_server():
    from tests.replan.fake_openai import FakeOpenAI

    with FakeOpenAI() as fake:
        r = runner.invoke(app, ["eval", str(DATA / "replan_dev.jsonl"), "--json", "--strategy", "llm",
                                "--llm-base-url", fake.base_url, "--llm-model", "fake-chat"])
        assert r.exit_code == 0, r.output
        assert len(fake.requests) == 40 and json.loads(r.output)["n"] == 40
        fake.mode = "error"
        r = runner.invoke(app, ["eval", str(DATA / "replan_dev.jsonl"), "--strategy", "llm",
                                "--llm-base-url", fake.base_url])
        assert r.exit_code == 1 and "llm_bad_response" in r.output
