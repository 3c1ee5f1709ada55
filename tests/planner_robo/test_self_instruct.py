"""Self-instruct with template feedback, against a fake OpenAI-compatible endpoint (no LLM here)."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import httpx
from robogpt_planner.training.dataset.build import build
from robogpt_planner.training.dataset.self_instruct import SelfInstruct, feedback, repair
from robogpt_shared.contracts.plan import parse_plan_text
from robogpt_shared.plan import expand_all

ROOT = Path(__file__).resolve().parents[2]
GOOD = "Instruction: Put the mug in the cabinet.\nPlan:\nNavigate Mug\nPickup Mug\nNavigate Cabinet\nOpen Cabinet\nPut Mug\nClose Cabinet"
REPAIRABLE = "Instruction: put an apple in the fridge\nPlan:\n1. Navigate Apple\n2. Pickup Apple\n3. Navigate refrigerator\n4. Put Apple"
BAD_ACTION = "Instruction: Fly the apple to the moon.\nPlan:\nFly Apple"
NO_TEMPLATE = "Instruction: put the apple on the table\nPlan:\nNavigate DiningTable\nPut Apple"
MISMATCH = "Instruction: Put the book on the bed.\nPlan:\nNavigate Apple\nPickup Apple\nNavigate CounterTop\nPut Apple"
ANSWERS = [GOOD, REPAIRABLE, BAD_ACTION, NO_TEMPLATE, MISMATCH]


def fake_llm() -> httpx.Client:
    answers = itertools.cycle(ANSWERS)
    seen = []

    def handler(request: httpx.Request) -> httpx.Response:
        body = json.loads(request.content)
        seen.append(body)
        assert request.url.path == "/v1/chat/completions" and body["messages"][0]["role"] == "system"
        return httpx.Response(200, json={"choices": [{"message": {"role": "assistant", "content": next(answers)}}]})

    return httpx.Client(transport=httpx.MockTransport(handler))


def test_feedback_keeps_repairs_and_drops() -> None:
    instruction, goals, repaired = feedback(GOOD)
    assert instruction == "Put the mug in the cabinet." and not repaired and goals[0].parent == "Cabinet"
    _, goals, repaired = feedback(REPAIRABLE)
    assert repaired and [s.text for s in expand_all(goals)][-3:] == ["Open Fridge", "Put Apple", "Close Fridge"]
    assert "action list" in feedback(BAD_ACTION)
    assert "template" in feedback(NO_TEMPLATE)
    assert "does not name" in feedback(MISMATCH)


def test_repair_inserts_open_and_close() -> None:
    steps = parse_plan_text("Navigate Apple\nPickup Apple\nNavigate Drawer\nNavigate Drawer\nPut Apple")
    assert [s.text for s in repair(steps)][2:] == ["Navigate Drawer", "Open Drawer", "Put Apple", "Close Drawer"]


def test_self_instruct_feeds_the_build(tmp_path: Path) -> None:
    gen = SelfInstruct("http://llm.test/v1", "m", client=fake_llm())
    extra = gen.examples(10, ROOT / "data/alfred/alfred_train.jsonl.zst")
    counts = {k: 0 for k in ("quantity", "hidden", "prefix", "compound", "long", "ontology", "robust")}
    report = build(ROOT / "data/alfred/alfred_train.jsonl.zst", tmp_path, counts=counts, extra=extra, limit_alfred=2)
    assert gen.stats["asked"] == 10 and gen.stats["kept"] == 4 and gen.stats["dropped"] == 6
    assert gen.stats["repaired"] == 2
    rows = [json.loads(line) for line in (tmp_path / "planning.jsonl").read_text().splitlines()]
    mine = [r for r in rows if r["source"] == "self_instruct"]
    assert len(mine) == 4 and report.sources["self_instruct"] == 4
    assert {r["category"] for r in mine} == {"pick_and_place_simple"}
