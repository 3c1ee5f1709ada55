"""The Python client against the running stack: a real episode created, followed to its end and
waited for with `RoboGPT` (sync), a plan from the planner, and the async client's stream and errors
over real HTTP (uvicorn, not an ASGI transport)."""

from __future__ import annotations

import pytest

from robogpt_shared.clients import AsyncRoboGPT, RoboGPT
from robogpt_shared.contracts.episode import EpisodeStatus
from robogpt_shared.contracts.orchestrator import UnknownTask
from tests.integration.stack import Stack

pytestmark = pytest.mark.integration
TRAJECTORY = "valid_seen/pick_and_place_simple-SoapBottle-None-Cabinet-414/trial_T20190908_110131_524518"
INSTRUCTION = "Put the soap bottle in the cabinet under the sink."


def _client(stack: Stack, cls=RoboGPT):
    """The stack's addresses and token as `robogpt up` wrote them; a stack started elsewhere
    (ROBOGPT_BASE_URL) by its orchestrator URL (the API token, if any, from the environment)."""
    return cls.from_stack(stack.home) if stack.home is not None else cls(stack.orchestrator)


def test_a_real_episode_created_followed_and_waited_for(stack: Stack):
    with _client(stack) as robo:
        created = robo.episodes.create(INSTRUCTION, trajectory=TRAJECTORY)
        assert created.status is EpisodeStatus.QUEUED
        events = list(robo.episodes.follow(created.episode_id))
        episode = robo.episodes.wait(created.episode_id, timeout=60)
    types = [e.type for e in events]
    assert types[0] == "status" and events[0].status is EpisodeStatus.RUNNING
    assert {"plan", "subgoal", "step"} <= set(types)
    assert events[-1].finished and events[-1].status is EpisodeStatus.SUCCEEDED
    assert all(e.id for e in events) and len({e.id for e in events}) == len(events)
    assert episode.status is EpisodeStatus.SUCCEEDED, episode.failure
    assert [(s.action, s.object) for s in episode.plan[:2]] == [("Navigate", "SoapBottle"), ("Pickup", "SoapBottle")]
    assert episode.metrics is not None and episode.metrics.success
    assert episode.steps_taken > 0 and types.count("step") > 0


def test_a_plan_from_the_planner(stack: Stack):
    if stack.home is None:
        pytest.skip("the planner is not published by a stack started elsewhere (ROBOGPT_BASE_URL)")
    with _client(stack) as robo:
        plan = robo.plan(INSTRUCTION)
    assert [(s.action, s.object) for s in plan.plan[:2]] == [("Navigate", "SoapBottle"), ("Pickup", "SoapBottle")]
    assert plan.backend and plan.latency_ms >= 0


async def test_the_async_client_follows_a_cancelled_episode_and_maps_errors(stack: Stack):
    async with _client(stack, AsyncRoboGPT) as robo:
        created = await robo.episodes.create(INSTRUCTION, trajectory=TRAJECTORY, options={"max_steps": 50})
        await robo.episodes.cancel(created.episode_id)
        events = [e async for e in robo.episodes.follow(created.episode_id)]
        assert events and events[-1].status is EpisodeStatus.CANCELLED
        assert (await robo.episodes.wait(created.episode_id, timeout=30)).status is EpisodeStatus.CANCELLED
        with pytest.raises(UnknownTask):
            await robo.episodes.create(INSTRUCTION, trajectory="valid_seen/no_such_task/trial_0")
