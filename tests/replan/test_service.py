"""Service logic without HTTP: plan rewriting and request normalisation."""

from __future__ import annotations

import pytest

from robogpt_shared.contracts.plan import parse_plan_text, plan_text
from robogpt_shared.contracts.replan import Candidate, ReplanRequest, UnknownCandidateType
from robogpt_replan.service import rewrite_plan

PLAN = parse_plan_text("Navigate Apple, Slice Apple, Pickup AppleSliced, Navigate Fridge, Put AppleSliced")


def test_rewrite_follows_sliced_types_when_both_exist():
    plan, changed = rewrite_plan(PLAN, "Apple", "Tomato")
    assert plan_text(plan).splitlines() == ["Navigate Tomato", "Slice Tomato", "Pickup TomatoSliced",
                                            "Navigate Fridge", "Put TomatoSliced"]
    assert changed == [0, 1, 2, 4]


def test_rewrite_leaves_sliced_steps_without_a_sliced_replacement():
    plan, changed = rewrite_plan(PLAN, "Apple", "Egg")  # no EggSliced type
    assert [s.object for s in plan] == ["Egg", "Egg", "AppleSliced", "Fridge", "AppleSliced"] and changed == [0, 1]


def test_rewrite_only_touches_the_target():
    plan, changed = rewrite_plan(PLAN, "Fridge", "Microwave")
    assert changed == [3] and plan[3].object == "Microwave" and plan[:3] == PLAN[:3]


def test_query_normalises_merges_and_keeps_most_pixels(service):
    q = service.query(ReplanRequest(target=" sink basin ", candidates=[
        Candidate(object_type="counter top", pixels=5), Candidate(object_type="CounterTop", pixels=90),
        Candidate(object_type="faucet")], threshold=0.4))
    assert (q.target, q.target_type, q.candidates, q.threshold) == ("sink basin", "SinkBasin",
                                                                   ("CounterTop", "Faucet"), 0.4)
    assert q.pixels == {"CounterTop": 90, "Faucet": 0}
    assert service.query(ReplanRequest(target="x", candidates=[])).threshold == service.threshold == 0.75


def test_query_rejects_unknown_candidates(service):
    with pytest.raises(UnknownCandidateType) as err:
        service.query(ReplanRequest(target="x", candidates=[Candidate(object_type=f"Moon{i % 25}") for i in range(60)]))
    assert err.value.detail == {"unknown": [f"Moon{i}" for i in range(20)]}  # distinct, capped at 20
    assert err.value.message.startswith("60 candidate(s)")
