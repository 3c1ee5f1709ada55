"""Expansion per spec/plan.md, checked against every worked example and the generalization dev set."""

import json
from pathlib import Path

import pytest
from robogpt_shared.plan import (
    Goal,
    PlanError,
    PlanStep,
    TaskType,
    adapt,
    expand,
    expand_all,
    goal_from_record,
    parse_environment,
    plan_text,
    reference_plan,
)

DATA = Path(__file__).parent / "data"
EXAMPLES = [json.loads(line) for line in (DATA / "plan_examples.jsonl").read_text().splitlines() if line.strip()]
GENDEV = {
    r["id"]: r
    for r in (json.loads(line) for line in (DATA / "generalization_dev.jsonl").read_text().splitlines() if line)
}
T = TaskType


def text(plan):
    return plan_text(plan).replace("\n", ", ")


@pytest.mark.parametrize("record", EXAMPLES, ids=[r["id"].split("/")[1] for r in EXAMPLES])
def test_every_worked_example_expands_exactly(record):
    expected = [PlanStep.model_validate(s) for s in record["plan"]]
    assert text(expand(goal_from_record(record))) == text(expected)


def test_examples_cover_all_seven_types_and_sliced():
    assert {r["task_type"] for r in EXAMPLES} == {t.value for t in TaskType}
    assert any(r["sliced"] and r["task_type"] == "pick_two_obj_and_place" for r in EXAMPLES)


def test_spec_worked_example_heat_sliced():
    plan = expand(Goal(T.PICK_HEAT_THEN_PLACE, "Apple", parent="DiningTable", sliced=True))
    assert text(plan) == (
        "Navigate Knife, Pickup Knife, Navigate Apple, Slice Apple, Put Knife, Pickup AppleSliced, "
        "Navigate Microwave, Open Microwave, Put AppleSliced, Close Microwave, ToggleOn Microwave, "
        "ToggleOff Microwave, Open Microwave, Pickup AppleSliced, Close Microwave, "
        "Navigate DiningTable, Put AppleSliced"
    )


def test_two_objects_sliced_second_obtain_is_plain():
    plan = expand(Goal(T.PICK_TWO_OBJ_AND_PLACE, "Tomato", parent="CounterTop", sliced=True))
    assert text(plan).count("Slice Tomato") == 1
    assert text(plan).endswith("Navigate TomatoSliced, Pickup TomatoSliced, Navigate CounterTop, Put TomatoSliced")


def test_reference_plan_expands_high_pddl_records():
    record = dict(EXAMPLES[0])
    record["plan"] = [{"high_idx": 0, "action": "GotoLocation", "args": ["dresser"]}]
    assert reference_plan(record) == reference_plan(EXAMPLES[0])
    del record["plan"]
    assert reference_plan(record) == reference_plan(EXAMPLES[0])


def test_names_are_normalised_and_unknown_rejected():
    assert expand(Goal(T.PICK_AND_PLACE_SIMPLE, "spray bottle", parent="cabinet"))[0].object == "SprayBottle"
    with pytest.raises(PlanError):
        expand(Goal(T.PICK_AND_PLACE_SIMPLE, "Unicorn", parent="Cabinet"))
    with pytest.raises(PlanError):
        expand(Goal(T.PICK_AND_PLACE_SIMPLE, "Apple"))  # no parent
    with pytest.raises(PlanError):
        goal_from_record({"task_type": "juggle", "object": "Apple"})


# The generalization dev set, each written as goals; the expansion must equal the reference exactly.
G = Goal
GENDEV_GOALS = {
    "gendev-quantity-01": [G(T.PICK_AND_PLACE_SIMPLE, "Pencil", "Drawer", count=3)],
    "gendev-quantity-02": [G(T.PICK_AND_PLACE_SIMPLE, "Egg", "Bowl", count=4)],
    "gendev-quantity-03": [G(T.PICK_AND_PLACE_SIMPLE, "KeyChain", "Dresser", count=3)],
    "gendev-quantity-04": [G(T.PICK_AND_PLACE_SIMPLE, "Candle", "Shelf", count=5)],
    "gendev-hidden-01": [G(T.PICK_AND_PLACE_SIMPLE, "CD", "Desk", container="Box")],
    "gendev-hidden-02": [G(T.PICK_AND_PLACE_WITH_MOVABLE_RECEP, "Pen", "Dresser", mrecep="Mug", container="Drawer")],
    "gendev-hidden-03": [G(T.PICK_HEAT_THEN_PLACE, "Bread", "CounterTop", container="Fridge")],
    "gendev-hidden-04": [G(T.PICK_AND_PLACE_SIMPLE, "KeyChain", "SideTable", container="Safe")],
    "gendev-prefix-01": [G(T.PICK_HEAT_THEN_PLACE, "Egg", "CounterTop", heat_source="StoveBurner", vessel="Pan")],
    "gendev-prefix-02": [G(T.PICK_CLEAN_THEN_PLACE, "SoapBar", "CounterTop", basin="BathtubBasin")],
    "gendev-prefix-03": [G(T.LOOK_AT_OBJ_IN_LIGHT, "CreditCard", toggle="FloorLamp")],
    "gendev-prefix-04": [G(T.PICK_AND_PLACE_SIMPLE, "AppleSliced", "Fridge")],
    "gendev-compound-01": [G(T.PICK_CLEAN_THEN_PLACE, "Ladle", "Drawer"), G(T.PICK_COOL_THEN_PLACE, "WineBottle", "CounterTop")],
    "gendev-compound-02": [G(T.PICK_HEAT_THEN_PLACE, "Tomato", "GarbageCan"), G(T.PICK_AND_PLACE_SIMPLE, "SaltShaker", "Drawer")],
    "gendev-compound-03": [G(T.PICK_TWO_OBJ_AND_PLACE, "Pen", "Desk"), G(T.LOOK_AT_OBJ_IN_LIGHT, "AlarmClock", toggle="DeskLamp")],
    "gendev-compound-04": [
        G(T.PICK_AND_PLACE_WITH_MOVABLE_RECEP, "Knife", "SinkBasin", mrecep="Pot"),
        G(T.PICK_COOL_THEN_PLACE, "Lettuce", "DiningTable"),
    ],
    "gendev-long-01": [
        G(T.PICK_AND_PLACE_SIMPLE, "Lettuce", "Fridge"),
        G(T.PICK_TWO_OBJ_AND_PLACE, "Tomato", "Bowl"),
        G(T.PICK_AND_PLACE_SIMPLE, "Bread", "CounterTop"),
        G(T.PICK_AND_PLACE_SIMPLE, "PepperShaker", "Cabinet"),
        G(T.PICK_AND_PLACE_SIMPLE, "WineBottle", "DiningTable"),
    ],
    "gendev-long-02": [
        G(T.PICK_TWO_OBJ_AND_PLACE, "Book", "Shelf"),
        G(T.PICK_AND_PLACE_SIMPLE, "Watch", "Drawer"),
        G(T.PICK_AND_PLACE_SIMPLE, "CD", "Drawer"),
        G(T.PICK_AND_PLACE_SIMPLE, "Laptop", "Bed"),
        G(T.LOOK_AT_OBJ_IN_LIGHT, "Pencil", toggle="DeskLamp"),
    ],
    "gendev-long-04": [
        G(T.PICK_CLEAN_THEN_PLACE, "Cloth", "Cabinet", count=2),
        G(T.PICK_AND_PLACE_SIMPLE, "Plunger", "Cabinet"),
        G(T.PICK_AND_PLACE_SIMPLE, "SoapBottle", "Toilet"),
    ],
}


def _long03():
    """Not a sequence of whole goals: slice lettuce, wash one slice, put it in a bowl, the bowl into
    the fridge; then wash the knife and leave it on the counter. Built from the same blocks."""
    # slice lettuce, wash one slice, put it in a bowl, bowl into fridge; then wash the knife -> counter
    from robogpt_shared.plan.expand import clean, place, slice_prefix, step

    first = slice_prefix("Lettuce") + clean("LettuceSliced")
    first += [step("Navigate", "Bowl"), step("Put", "LettuceSliced"), step("Pickup", "Bowl")] + place("Bowl", "Fridge")
    return first + expand(G(T.PICK_CLEAN_THEN_PLACE, "Knife", "CounterTop"))


@pytest.mark.parametrize("case_id", sorted(GENDEV))
def test_generalization_dev_is_expressible(case_id):
    expected = [PlanStep.model_validate(s) for s in GENDEV[case_id]["plan"]]
    plan = _long03() if case_id == "gendev-long-03" else expand_all(GENDEV_GOALS[case_id])
    assert text(plan) == text(expected)


def test_stove_heat_plan_matches_gendev():
    goal = adapt(G(T.PICK_HEAT_THEN_PLACE, "Egg", "CounterTop"), parse_environment("There is a stove and no microwave."))
    expected = [PlanStep.model_validate(s) for s in GENDEV["gendev-prefix-01"]["plan"]]
    assert expand(goal) == expected
