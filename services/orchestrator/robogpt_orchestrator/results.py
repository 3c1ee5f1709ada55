"""The step records of an evaluation's results.jsonl, packed: what the evaluation writes, and what
the viewer's replay and the leaderboard export read back."""

from __future__ import annotations

from typing import Any

from robogpt_shared.contracts.episode import StepRecord
from robogpt_shared.geometry import Pose


def pack_step(record: StepRecord) -> list[Any]:
    """A step record as results.jsonl keeps it (what a replay needs, compactly):
    [action, object_id, success, plan_step, x, z, rotation, horizon, error_message]."""
    p = record.pose
    pose = [round(p.x, 4), round(p.z, 4), round(p.rotation, 3), round(p.horizon, 3)] if p else [None] * 4
    return [record.action, record.object_id, record.success, record.plan_step, *pose,
            None if record.success else record.error_message]


def unpack_step(index: int, packed: list[Any]) -> StepRecord:
    action, object_id, success, plan_step, x, z, rotation, horizon, error = packed
    pose = None if x is None else Pose(x=x, z=z, rotation=rotation, horizon=horizon)
    return StepRecord(index=index, action=action, object_id=object_id, success=success, plan_step=plan_step,
                      pose=pose, error_message=error)
