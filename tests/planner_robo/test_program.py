"""Goals ↔ label rows, and the one canonical spelling of a goal."""

from __future__ import annotations

import random

import pytest
from robogpt_planner.model.program import (
    END,
    IGNORE,
    SLOTS,
    TASKS,
    canonical_goal,
    goal_from_dict,
    goal_from_labels,
    goal_labels,
    goal_to_dict,
    program_labels,
)
from robogpt_planner.training.dataset import templates
from robogpt_shared.plan import Goal, TaskType, expand


def sampled_goals(n: int, seed: int = 0) -> list[Goal]:
    rng, scenes, out = random.Random(seed), templates.Scenes(), []
    for category in ("quantity", "hidden", "prefix", "compound", "long", "ontology"):
        for _ in range(n):
            kwargs = {"alfred": None} if category == "compound" else {}
            _, goals = templates.GENERATORS[category](scenes, rng, **kwargs)
            out += goals
    return out


def test_labels_round_trip_for_every_kind_of_goal() -> None:
    for g in sampled_goals(40):
        c = canonical_goal(g)
        row = dict(zip(SLOTS, goal_labels(c), strict=True))
        back = goal_from_labels(row)
        assert expand(back) == expand(g)
        assert canonical_goal(back) == c
        assert goal_from_dict(goal_to_dict(c)) == c


def test_canonical_goal_spells_repeated_placing_as_pick_two() -> None:
    g = canonical_goal(Goal(TaskType.PICK_AND_PLACE_SIMPLE, "Pencil", "Drawer", count=3))
    assert g.task_type is TaskType.PICK_TWO_OBJ_AND_PLACE and g.count == 3
    two = canonical_goal(Goal(TaskType.PICK_AND_PLACE_SIMPLE, "Pencil", "Drawer", count=2))
    assert two.task_type is TaskType.PICK_TWO_OBJ_AND_PLACE and two.count is None
    one = canonical_goal(Goal(TaskType.PICK_TWO_OBJ_AND_PLACE, "Pencil", "Drawer", count=1))
    assert one.task_type is TaskType.PICK_AND_PLACE_SIMPLE and one.count is None


def test_program_ends_with_end_and_ignores_slots_that_do_not_apply() -> None:
    look = Goal(TaskType.LOOK_AT_OBJ_IN_LIGHT, "Book", toggle="DeskLamp")
    rows = program_labels([look])
    assert len(rows) == 2 and rows[-1][0] == TASKS.index(END)
    row = dict(zip(SLOTS, rows[0], strict=True))
    assert row["parent"] == IGNORE and row["mrecep"] == IGNORE and row["toggle"] >= 0
    with pytest.raises(ValueError):
        program_labels([])
