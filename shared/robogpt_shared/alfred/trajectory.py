"""What an ALFRED traj_data says, read in one place: its annotations, step-by-step instructions,
the planner-style record of its PDDL parameters, and its expert (reference) plan.

Every reader takes the parsed JSON object as it comes (a shipped row or a traj_data.json) and
never fails on a missing part: an absent annotation is None, an unplannable record has no plan.
"""

from __future__ import annotations

from typing import Any

from robogpt_shared.contracts.plan import PlanStep
from robogpt_shared.plan.alfred import reference_plan
from robogpt_shared.plan.expand import PlanError

MAX_STEP_INSTRUCTIONS = 64


def _anns(traj: dict[str, Any]) -> list[dict[str, Any]]:
    return (traj.get("turk_annotations") or {}).get("anns") or []


def annotation(traj: dict[str, Any], index: int = 0) -> str | None:
    """The goal instruction (`task_desc`) of annotation `index` (the last one if there are fewer)."""
    anns = _anns(traj)
    return anns[min(index, len(anns) - 1)].get("task_desc") if anns else None


def step_instructions(traj: dict[str, Any], index: int = 0) -> list[str] | None:
    """Annotation `index`'s step-by-step instructions (`high_descs`), None when it has none."""
    anns = _anns(traj)
    if not anns:
        return None
    steps = [d.strip() for d in anns[min(index, len(anns) - 1)].get("high_descs") or [] if d and d.strip()]
    return steps[:MAX_STEP_INSTRUCTIONS] or None


def annotation_indices(traj: dict[str, Any], which: str = "all") -> list[int]:
    """Every annotation's index (`which="all"`), or just the first."""
    anns = _anns(traj)
    return list(range(len(anns))) if which == "all" and anns else [0]


def record(traj: dict[str, Any]) -> dict[str, Any]:
    """The planner-style record (task_type, object, parent, mrecep, sliced, toggle)."""
    p = traj.get("pddl_params") or {}
    return {"task_type": traj.get("task_type"), "object": p.get("object_target"), "parent": p.get("parent_target"),
            "mrecep": p.get("mrecep_target"), "sliced": p.get("object_sliced"), "toggle": p.get("toggle_target")}


def expert_plan(traj: dict[str, Any]) -> list[PlanStep] | None:
    """The reference plan of its PDDL parameters (spec/plan.md), None when they make no plan."""
    try:
        return reference_plan(record(traj))
    except (PlanError, ValueError):
        return None
