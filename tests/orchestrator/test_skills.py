"""The skills on real valid_seen tasks, driven by the reference plan (the planner is not under test):
each task is one that an earlier agent failed for the reason its test names."""

from __future__ import annotations

import uuid

import pytest

pytest.importorskip("robogpt_simulator", reason="needs the built-in simulator")

from robogpt_cli.inprocess import InProcessFactory
from robogpt_orchestrator.agent.episode import LoopOptions, Progress, run_episode
from robogpt_orchestrator.tasks import resolve_task
from robogpt_shared.contracts.episode import AlfredTask, StepRecord

pytestmark = pytest.mark.asyncio(loop_scope="module")  # the factory's clients live on one loop


@pytest.fixture(scope="module")
def factory(redis_url):
    return InProcessFactory(redis_url, key_prefix=f"s{uuid.uuid4().hex[:6]}:")


def trajectory(fragment: str) -> str:
    from robogpt_shared.alfred import load_split

    return next(t for t in sorted(load_split("valid_seen")) if fragment in t)


async def run_reference(factory, fragment: str) -> tuple[object, list[StepRecord]]:
    downstream = await factory.bundle("gt")
    task = resolve_task(AlfredTask(trajectory=trajectory(fragment)), [])
    reset = await downstream.simulator.reset(task.reset)
    steps: list[StepRecord] = []

    async def on_step(record: StepRecord) -> None:
        steps.append(record)

    try:
        outcome = await run_episode(downstream, reset, task.reference, LoopOptions(replan=False),
                                    Progress(on_step=on_step))
    finally:
        await downstream.simulator.close_episode(reset.episode_id)
    return outcome, steps


async def test_pick_two_puts_the_second_object_into_the_same_drawer(factory):
    outcome, steps = await run_reference(factory, "pick_two_obj_and_place-Spatula-None-Drawer-13/")
    puts = [s.object_id for s in steps if s.action == "PutObject" and s.success]
    assert len(puts) == 2 and puts[0] == puts[1]
    assert outcome.goal.success


async def test_putting_the_knife_down_skips_a_closed_drawer(factory):
    outcome, steps = await run_reference(factory, "pick_cool_then_place_in_recep-BreadSliced-None-Microwave-11/")
    assert not any(s.action == "PutObject" and "is closed" in (s.error_message or "") for s in steps)
    assert outcome.goal.success


async def test_a_cooled_slice_is_taken_back_out_of_the_fridge_not_another_slice(factory):
    outcome, steps = await run_reference(factory, "pick_cool_then_place_in_recep-AppleSliced-None-SideTable-21/")
    picked = [s.object_id for s in steps if s.action == "PickupObject" and s.success and "Sliced" in s.object_id]
    assert len(picked) == 2 and picked[0] == picked[1]
    assert outcome.goal.success


async def test_a_lamp_out_of_the_first_views_is_found_by_covering_the_room(factory):
    outcome, steps = await run_reference(factory, "look_at_obj_in_light-Bowl-None-DeskLamp-316/")
    assert outcome.end_reason == "plan_done" and outcome.goal.success
    assert any(s.action == "ToggleObjectOn" and s.success for s in steps)
