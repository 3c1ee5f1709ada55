"""Affordance before similarity: the role a plan gives the target, and the ontology's check of it."""

from __future__ import annotations

import asyncio

from robogpt_shared.contracts.plan import PlanStep
from robogpt_shared.contracts.replan import Candidate, Needs, ReplanRequest

from robogpt_replan.roles import failures, needs_from_plan


def plan(*steps: str) -> list[PlanStep]:
    return [PlanStep.parse(s) for s in steps]


def test_the_role_comes_from_the_steps_on_the_target():
    knife = plan("Navigate Knife", "Pickup Knife", "Navigate Apple", "Slice Apple", "Navigate CounterTop",
                 "Put CounterTop")
    assert needs_from_plan(knife, "Knife") == Needs(affordances=["cuts", "pickupable"], fits_in=["CounterTop"])
    apple = plan("Navigate Apple", "Pickup Apple", "Navigate Microwave", "Open Microwave", "Put Microwave")
    assert needs_from_plan(apple, "Apple").affordances == ["heatable", "pickupable"]
    assert needs_from_plan(apple, "Microwave") == Needs(affordances=["openable"], holds=["Apple"])
    sliced = plan("Slice Tomato", "Pickup TomatoSliced", "Navigate Fridge", "Put Fridge")
    assert needs_from_plan(sliced, "Tomato").affordances == ["coolable", "pickupable", "sliceable"]
    assert needs_from_plan(plan("Navigate DeskLamp", "ToggleOn DeskLamp"), "DeskLamp").affordances == ["toggleable"]


def test_the_check_reads_the_ontology():
    assert failures("Pot", Needs(affordances=["openable"], holds=["Apple"])) == ["openable"]
    assert failures("Spoon", Needs(affordances=["cuts"])) == ["cuts"]
    assert failures("ButterKnife", Needs(affordances=["cuts", "pickupable"])) == []
    assert failures("Sofa", Needs(holds=["Pillow"])) == []
    assert failures("Toaster", Needs(affordances=["pickupable"], fits_in=["Fridge"])) == ["pickupable", "fits in Fridge"]


def test_a_candidate_that_fails_the_role_is_never_chosen_and_says_why(service):
    steps = plan("Navigate Fridge", "Open Fridge", "Put Fridge")
    r = asyncio.run(service.replan(ReplanRequest(target="Fridge", plan=steps,
                                                 candidates=[Candidate(object_type=t) for t in ("Pot", "Microwave")])))
    assert r.replacement is None and r.needs.affordances == ["openable"]
    pot = next(c for c in r.ranked if c.object_type == "Pot")
    assert "openable" in pot.fails
    r = asyncio.run(service.replan(ReplanRequest(target="Spoon", needs=Needs(affordances=["cuts"]),
                                                 candidates=[Candidate(object_type="Ladle")])))
    assert r.replacement is None and r.ranked[0].fails == ["cuts"]


def test_an_unknown_type_in_needs_is_a_422(client):
    r = client.post("/replan", json={"target": "Fridge", "candidates": [{"object_type": "Pot"}],
                                     "needs": {"holds": ["Unobtainium"]}})
    assert r.status_code == 422 and r.json()["error"]["code"] == "unknown_need_type"
