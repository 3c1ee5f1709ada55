"""Replay ALFRED's expert `plan.low_actions` from the initial state and check the goal.

Every action runs through the same rules an agent meets (visibility, reach, accept rules, open
containers). A failure is attributed to its first cause: the first failed action (`<Action>: <why>`),
a 4xx the action raised (unknown object id, ...), a corrupt file, or `goal_not_met` when every action
succeeded but the goal conditions do not hold at the end.
"""

from __future__ import annotations

import re
from collections import Counter
from dataclasses import asdict, dataclass
from typing import Any

from pydantic import ValidationError
from robogpt_shared.contracts.simulator import Action, ResetRequest
from robogpt_shared.kit.errors import ServiceError

from robogpt_simulator.backends.builtin import BuiltinSimulator


@dataclass
class ReplayResult:
    name: str
    success: bool
    cause: str | None
    steps: int
    failures: int
    goal_condition_fraction: float
    first_failure: str | None = None


def to_action(api: dict[str, Any]) -> Action:
    name = api.get("action")
    if name == "PutObject":
        return Action(action=name, object_id=api.get("objectId"), receptacle_object_id=api.get("receptacleObjectId"))
    return Action(action=str(name), object_id=api.get("objectId"))


def _cause_of(msg: str, action: str) -> str:
    """A short category for a failure message (ids and coordinates stripped)."""
    text = re.sub(r"[A-Za-z]+\|[^ )]+", "<id>", msg)
    text = re.sub(r"\(?-?\d+(\.\d+)?, -?\d+(\.\d+)?\)?", "<pos>", text)
    text = re.sub(r"-?\d+", "<n>", text)
    return f"{action}: {text}"


def replay(traj: Any, name: str = "traj", sim: BuiltinSimulator | None = None) -> ReplayResult:
    sim = sim or BuiltinSimulator(render=False)
    if isinstance(traj, Exception):
        return ReplayResult(name, False, "corrupt_file: not JSON", 0, 0, 0.0)
    try:
        sim.reset(options=ResetRequest(traj_data=traj, render=False))
    except ServiceError as exc:
        return ReplayResult(name, False, f"reset: {exc.code}", 0, 0, 0.0, exc.message)
    first: tuple[str, str] | None = None
    for step in sim.episode.expert_actions:
        try:
            action = to_action(step["api_action"])
        except ValidationError as exc:
            return ReplayResult(name, False, "corrupt_action", sim.steps, sim.failures, 0.0, str(exc)[:200])
        try:
            result = sim.step(action)
        except ServiceError as exc:
            cause = first or (f"{step['api_action'].get('action')}: {exc.code}", exc.message)
            return ReplayResult(name, False, cause[0], sim.steps, sim.failures,
                                sim.goal_status().goal_condition_fraction, cause[1])
        if not result.action_success and first is None:
            first = (_cause_of(result.error_message, step["api_action"]["action"]), result.error_message)
        if result.truncated:
            break
    status = sim.goal_status()
    cause = None if status.success else (first[0] if first else "goal_not_met")
    return ReplayResult(name, status.success, cause, sim.steps, sim.failures, status.goal_condition_fraction,
                        first[1] if first else None)


def summarise(results: list[ReplayResult]) -> dict[str, Any]:
    causes = Counter(r.cause for r in results if not r.success)
    return {"total": len(results), "success": sum(r.success for r in results),
            "success_rate": round(sum(r.success for r in results) / len(results), 4) if results else 0.0,
            "by_failure_cause": dict(causes.most_common())}


def as_dict(result: ReplayResult) -> dict[str, Any]:
    return asdict(result)
