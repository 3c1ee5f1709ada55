"""Cutting an instruction that says its tasks in sequence into one clause per task."""

from __future__ import annotations

import pytest
from robogpt_planner.model.clauses import clauses


@pytest.mark.parametrize(("text", "want"), [
    ("Put the watch in a drawer, then wash a tomato slice. After that, put a hot potato slice on the counter.",
     ["Put the watch in a drawer.", "Wash a tomato slice.", "Put a hot potato slice on the counter."]),
    ("Move a spray bottle to the counter; then move a cool lettuce into the pot, and finally place a remote on a couch",
     ["Move a spray bottle to the counter.", "Move a cool lettuce into the pot.", "Place a remote on a couch."]),
    ("Put the watch in a drawer, then put the keys in the drawer.",
     ["Put the watch in a drawer.", "Put the keys in the drawer."]),
    # walking somewhere is no task: it goes with the clause that acts there
    ("Put a mug in the sink, then go to the fridge and then take an egg out and put it on the table.",
     ["Put a mug in the sink.", "Go to the fridge and then take an egg out and put it on the table."]),
])
def test_a_sequence_of_tasks_is_cut_at_its_sequencing_words(text: str, want: list[str]) -> None:
    assert clauses(text) == want


@pytest.mark.parametrize("text", [
    "slice a tomato, put the knife in the sink and the slice in the fridge",  # no sequencing word
    "Pick up the apple, then put it in the fridge.",  # "it": the same task goes on
    "Take the apple, then heat it, and then put it on the table.",
    "Wash the apple, then put the apple on the table.",  # the same object named again
    "Grab a spoon and drop it into a plate, then move the plate to the table.",  # a movable receptacle
    "Pick up the clock and then turn on the desk lamp.",  # looking at it by the lamp is one task
    "Put the books on the shelf, the watch and then the CD in the drawer.",  # list items, no verb
    "Go to the counter, then pick up the apple and put it in the fridge.",
    "Put the apple in the fridge.",
])
def test_one_task_is_not_cut(text: str) -> None:
    assert clauses(text) == [text]
