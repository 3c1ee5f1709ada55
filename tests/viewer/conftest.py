"""Fixtures of the viewer tier: a short episode (the expert's actions of a valid_seen task) acted out
by the agent's Body (in-process simulator, gt perception on a real Redis): its step records and the
live observation after every step."""

from __future__ import annotations

import asyncio
import os
from dataclasses import dataclass
from pathlib import Path

import pytest

from robogpt_shared.contracts.episode import StepRecord
from robogpt_shared.contracts.perception import CreateMapRequest
from robogpt_shared.contracts.simulator import Observation, ResetRequest

TRAJECTORY = "valid_seen/pick_and_place_simple-SoapBottle-None-Cabinet-414/trial_T20190908_110131_524518"
TASK = {"kind": "alfred", "trajectory": TRAJECTORY}


@dataclass
class LiveRun:
    task: dict
    records: list[StepRecord]
    observations: list[Observation]  # observations[k]: after k actions (0 = the reset)


async def _act_out(redis_url: str) -> LiveRun:
    from robogpt_orchestrator.agent.body import Body
    from robogpt_orchestrator.agent.downstream import InProcessFactory
    from robogpt_simulator.inprocess import InProcessSimulatorClient

    sim = InProcessSimulatorClient()
    perception = InProcessFactory(redis_url, key_prefix="viewer-test:")._perception("gt")
    reset = await sim.reset(ResetRequest(trajectory_id=TRAJECTORY, seed=0))
    await perception.create_map("viewer-live", CreateMapRequest(targets=["SoapBottle", "Cabinet"], scene=reset.scene))
    records: list[StepRecord] = []
    observations = [reset.observation]

    async def on_step(record: StepRecord) -> None:
        records.append(record)

    body = Body(sim, perception, reset.episode_id, "viewer-live", reset.observation, on_step=on_step)
    await body.perceive()

    async def act(name: str, **kw) -> bool:
        ok = await body.act(name, **kw)
        observations.append(body.observation)
        return ok

    from robogpt_simulator.dataset import find_trajectory

    for low in find_trajectory(TRAJECTORY)["plan"]["low_actions"]:  # the expert's path: moves and interactions
        api = low["api_action"]
        if api["action"] == "PutObject":
            await act("PutObject", receptacle=api["receptacleObjectId"])
        else:
            await act(api["action"], object_id=api.get("objectId"))
    await perception.delete_map("viewer-live")
    await sim.close_episode(reset.episode_id)
    return LiveRun(TASK, records, observations)


@pytest.fixture(scope="session")
def live_run(redis_url) -> LiveRun:
    return asyncio.run(_act_out(redis_url))


@pytest.fixture(scope="session")
def artifacts() -> Path:
    path = Path(os.environ.get("ROBOGPT_ARTIFACTS") or Path(__file__).parent / "artifacts")
    path.mkdir(parents=True, exist_ok=True)
    return path
