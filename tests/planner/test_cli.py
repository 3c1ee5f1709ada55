"""`robogpt plan eval` / `robogpt plan match` (the typer sub-app, run in process)."""

import json
from pathlib import Path

from robogpt_cli.commands.plan import app
from typer.testing import CliRunner

DATA = Path(__file__).parent / "data"
ROOT = Path(__file__).resolve().parents[2]
runner = CliRunner()


def test_eval_json_on_the_worked_examples():
    r = runner.invoke(app, ["eval", str(DATA / "plan_examples.jsonl"), "--backend", "template", "--json"])
    assert r.exit_code == 0, r.output
    out = json.loads(r.output)
    assert out["n"] == 24 and out["backend"] == "template"
    assert sum(t["n"] for t in out["per_type"].values()) == 24 and len(out["per_type"]) == 7
    assert out["correct"] == round(out["hlp_acc"] * 24) and out["correct"] >= 18
    assert out["latency_ms"]["p50"] > 0 and out["errors"] == {}
    assert sum(c["n"] for c in out["confusion"]) == 24


def test_eval_table_by_category_with_steps(tmp_path):
    records = [json.loads(line) for line in (DATA / "generalization_dev.jsonl").read_text().splitlines()][:5]
    path = tmp_path / "dev.jsonl"
    path.write_text("\n".join(json.dumps(dict(r, low_level=["go"])) for r in records))
    r = runner.invoke(app, ["eval", str(path), "--backend", "template", "--with-steps"])
    assert r.exit_code == 0, r.output
    text = " ".join(r.output.split())  # rich wraps lines at the terminal width
    assert "HLP ACC" in text and "quantity" in text and "goal + steps" in text


def test_eval_bad_inputs(tmp_path):
    r = runner.invoke(app, ["eval", str(DATA / "plan_examples.jsonl"), "--backend", "gpt9"])
    assert r.exit_code == 2 and "unknown backend" in r.output
    bad = tmp_path / "bad.jsonl"
    bad.write_text('{"instruction": "Put the apple away."}\n')  # no plan and no task fields
    r = runner.invoke(app, ["eval", str(bad), "--backend", "template"])
    assert r.exit_code == 2 and "reference plan" in r.output
    notjson = tmp_path / "x.jsonl"
    notjson.write_text("hello\n")
    assert runner.invoke(app, ["eval", str(notjson), "--backend", "template"]).exit_code == 2


def test_match_json():
    r = runner.invoke(app, ["match", str(ROOT / "data/planner/match_llm_planner.jsonl"), "--no-embeddings", "--json"])
    assert r.exit_code == 0, r.output
    out = json.loads(r.output)
    assert out["subgoals"] == 872 and 0.5 <= out["exact"] <= 1.0 and out["embeddings"] is False


def test_run_one_instruction():
    r = runner.invoke(app, ["run", "Put a clean bar of soap in the tub.", "--backend", "template", "--json"])
    assert r.exit_code == 0, r.output
    out = json.loads(r.output)
    assert out["plan"][0] == {"action": "Navigate", "object": "SoapBar"} and out["subgoals"][0] == "find a soap bar"
    r = runner.invoke(app, ["run", "Put a heated egg on the counter.", "--backend", "template",
                            "--prefix", "There is a stove and no microwave."])
    assert r.exit_code == 0 and "ToggleOn StoveKnob" in r.output
    assert runner.invoke(app, ["run", "   ", "--backend", "template"]).exit_code == 2
