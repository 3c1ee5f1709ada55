"""Constrained decoding: whatever the network scores, the plan is valid or NoValidPlan is raised."""

from __future__ import annotations

import numpy as np
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from robogpt_planner.model.constrained_decode import NoValidPlan, choose_goal, decode
from robogpt_planner.model.network import NetConfig, PlannerNet
from robogpt_planner.model.program import slot_sizes, vocab
from robogpt_planner.plan_validator import validate
from robogpt_shared.ontology import load_ontology
from robogpt_shared.plan import TaskType


def random_net(seed: int) -> PlannerNet:
    torch.manual_seed(seed)
    net = PlannerNet(NetConfig(d_model=64, n_heads=2, n_layers=1, d_ff=64, d_kv=32), torch.randn(len(vocab().types), 384))
    for p in net.parameters():  # large random weights: sharp, arbitrary preferences
        torch.nn.init.normal_(p, std=0.5)
    return net.eval()


@settings(max_examples=8, deadline=None)
@given(seed=st.integers(0, 10_000), length=st.integers(1, 40))
def test_random_networks_only_ever_produce_valid_plans(seed: int, length: int) -> None:
    net = random_net(seed)
    states = np.random.default_rng(seed).normal(size=(length, 384)).astype(np.float32)
    try:
        out = decode(net, states)
    except NoValidPlan:
        return
    assert out.goals and validate(out.steps) is None
    onto = load_ontology()
    for s in out.steps:
        assert s.object in onto.objects


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 10_000), task=st.sampled_from(list(TaskType)))
def test_choose_goal_respects_receptacle_rules(seed: int, task: TaskType) -> None:
    rng = np.random.default_rng(seed)
    lp = {s: np.log(rng.dirichlet(np.ones(n) * 0.3) + 1e-12) for s, n in slot_sizes().items()}
    found = choose_goal(task, lp)
    assert found is not None
    _, _, goal = found
    onto = load_ontology()
    x = goal.target
    assert onto.objects[x].pickupable
    if goal.parent:
        holder = goal.mrecep or x
        assert onto.accepts(goal.parent, holder)
    if goal.mrecep:
        assert onto.accepts(goal.mrecep, x)
    if task is TaskType.PICK_HEAT_THEN_PLACE:
        assert onto.objects[x].heatable


def test_the_strongest_reading_wins_when_it_is_allowed() -> None:
    sizes = slot_sizes()
    lp = {s: np.full(n, -10.0) for s, n in sizes.items()}
    v = vocab()
    lp["object"][v.index("Apple")] = 0.0
    lp["parent"][v.index("Fridge")] = 0.0
    lp["parent"][v.index("Bed")] = 1.0  # higher, but a Bed does not take an apple in ALFRED's rules
    for s in ("sliced", "count", "container", "heat_source"):
        lp[s][0] = 0.0
    _, _, goal = choose_goal(TaskType.PICK_HEAT_THEN_PLACE, lp)
    assert (goal.object, goal.parent, goal.sliced) == ("Apple", "Fridge", False)
