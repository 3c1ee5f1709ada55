"""The symbolic validator: canonical plans pass, each broken precondition is caught."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from robogpt_planner.plan_validator import achieves, validate
from robogpt_shared.contracts.plan import parse_plan_text
from robogpt_shared.plan import Goal, TaskType, expand, goal_from_record, read_jsonl

ROOT = Path(__file__).resolve().parents[2]


def plan(text: str):
    return parse_plan_text(text.replace(";", "\n"))


def test_every_alfred_valid_seen_reference_plan_is_valid_and_achieves_its_goal() -> None:
    n = 0
    for r in read_jsonl(ROOT / "data/alfred/alfred_valid_seen.jsonl.zst"):
        g = goal_from_record(r)
        p = expand(g)
        assert validate(p) is None, r["id"]
        assert achieves(p, g) is None, r["id"]
        n += 1
    assert n == 820


def test_generalization_dev_plans_are_valid() -> None:
    rows = [json.loads(line) for line in (ROOT / "data/planner/generalization_dev.jsonl").read_text().splitlines() if line]
    assert len(rows) == 20
    for r in rows:
        steps = plan("\n".join(f"{s['action']} {s['object']}" for s in r["plan"]))
        assert validate(steps) is None, r["id"]


@pytest.mark.parametrize(("text", "reason"), [
    ("Put Apple", "not holding"),
    ("Navigate Apple; Pickup Apple; Navigate Egg; Pickup Egg", "already holds"),
    ("Navigate Apple; Pickup Apple; Navigate Fridge; Put Apple", "closed"),
    ("Navigate Apple; Pickup Apple; Navigate Bed; Open Bed", "cannot be opened"),
    ("Navigate Apple; Slice Apple", "knife"),
    ("Navigate Apple; Pickup Apple; Navigate Fridge; ToggleOn Faucet", "not in reach"),
    ("Navigate Laptop; Pickup Laptop; Navigate Toilet; Put Laptop", "does not accept"),
    ("Navigate Fridge; Pickup Fridge", "cannot be picked up"),
    ("Navigate Fridge; Close Fridge", "already closed"),
    ("Navigate Microwave; Open Microwave; ToggleOn Microwave", "open"),
])
def test_broken_preconditions_are_reported(text: str, reason: str) -> None:
    violation = validate(plan(text))
    assert violation is not None and reason in violation.reason


def test_empty_plan_is_invalid() -> None:
    assert validate([]) is not None


def test_achieves_checks_the_treatment_and_the_count() -> None:
    heat = Goal(TaskType.PICK_HEAT_THEN_PLACE, "Apple", "CounterTop")
    assert achieves(expand(heat), heat) is None
    simple = expand(Goal(TaskType.PICK_AND_PLACE_SIMPLE, "Apple", "CounterTop"))
    assert "not heat" in achieves(simple, heat)
    three = Goal(TaskType.PICK_TWO_OBJ_AND_PLACE, "Pencil", "Desk", count=3)
    two = expand(Goal(TaskType.PICK_TWO_OBJ_AND_PLACE, "Pencil", "Desk"))
    assert achieves(expand(three), three) is None
    assert "fewer than 3" in achieves(two, three)


def test_stove_heating_heats_what_is_in_the_pan() -> None:
    g = Goal(TaskType.PICK_HEAT_THEN_PLACE, "Egg", "CounterTop", heat_source="StoveBurner", vessel="Pan")
    assert achieves(expand(g), g) is None
