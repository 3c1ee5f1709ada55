"""Fixtures of the viewer tier: a short episode (the expert's actions of a valid_seen task) acted out
by the agent's Body (in-process simulator, gt perception on a real Redis): its step records and the
live observation after every step."""

from __future__ import annotations

import asyncio
import json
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
    from robogpt_cli.inprocess import InProcessFactory
    from robogpt_simulator.inprocess import InProcessSimulatorClient

    sim = InProcessSimulatorClient()
    perception = InProcessFactory(redis_url, key_prefix="viewer-test:").perception("gt")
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

    from robogpt_shared.alfred import find_trajectory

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


def write_evaluation(run: Path, live: LiveRun) -> Path:
    """An eval --out folder as `robogpt eval episodes` writes it: a success, a failure with a re-plan,
    and a line from before results carried replay data."""
    from robogpt_orchestrator.results import pack_step
    from robogpt_orchestrator.report import chart_png

    run.mkdir(parents=True, exist_ok=True)
    steps = [pack_step(r) for r in live.records]
    for i, packed in enumerate(steps):  # the plan step each action served: go to, pick up, go to, put
        packed[3] = 0 if i < 4 else 1 if i == 4 else 2 if i < 12 else 3
    metrics = {"success": True, "goal_conditions_met": 1, "goal_conditions_total": 1, "steps": len(steps),
               "expert_steps": 15, "hlp_correct": True}
    rows = [
        {"key": TRAJECTORY, "ablation": "full", "status": "succeeded", "failure": None, "metrics": metrics,
         "replans": 0, "plan": ["Navigate SoapBottle", "Pickup SoapBottle", "Navigate Cabinet", "Put Cabinet"],
         "replan_records": [], "instruction": "Put the soap bottle in the cabinet.", "options": {"seed": 0},
         "task": TASK, "steps": steps},
        {"key": TRAJECTORY, "ablation": "no-replan", "status": "failed", "failure": "target_not_found",
         "metrics": {**metrics, "success": False, "goal_conditions_met": 0, "steps": 6}, "replans": 1,
         "plan": ["Navigate SoapBottle", "Pickup SoapBottle", "Navigate Table", "Put Table"],
         "replan_records": [{"step_index": 2, "target": "Table", "replacement": "Desk", "similarity": 0.83}],
         "instruction": "Put the soap bottle on the table.", "options": {"seed": 0}, "task": TASK, "steps": steps[:6]},
        {"key": "old", "ablation": "full", "status": "failed", "failure": "goal_not_met", "metrics": None},
    ]
    (run / "results.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    summary = {"full": {"n": 1, "sr": 1.0, "plwsr": 0.9, "gc": 1.0, "plwgc": 0.9, "hlp_acc": 1.0, "mean_steps": 15.0,
                        "replans": 0},
               "no-replan": {"n": 2, "sr": 0.0, "plwsr": 0.0, "gc": 0.0, "plwgc": 0.0, "hlp_acc": 0.5,
                             "mean_steps": 6.0, "replans": 1}}
    (run / "table.json").write_text(json.dumps(summary))
    chart_png(summary, run / "table.png")
    return run
