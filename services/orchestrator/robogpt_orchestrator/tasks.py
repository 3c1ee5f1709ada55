"""What an episode's `task` names, turned into a simulator reset and (for ALFRED) a reference plan.

`alfred` tasks: a shipped trajectory id (`valid_seen/<task_folder>/<trial>`) or a `traj_data.json`
file. A file must resolve (symlinks followed) inside one of the configured data folders; anything
else is refused before a byte of it is read. `procedural` tasks pass their spec to the simulator.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from robogpt_shared.contracts.orchestrator import InvalidTask, TaskPathRefused, UnknownTask
from robogpt_shared.contracts.plan import PlanStep
from robogpt_shared.contracts.simulator import ProceduralSpec, ResetRequest
from robogpt_shared.kit.errors import NotFound
from robogpt_shared.plan.alfred import reference_plan
from robogpt_shared.plan.expand import PlanError

MAX_TRAJ_BYTES = 16 * 1024 * 1024


@dataclass
class ResolvedTask:
    reset: ResetRequest
    reference: list[PlanStep] | None
    annotation: str | None  # the trajectory's own instruction, when it has one


def alfred_record(traj: dict[str, Any]) -> dict[str, Any]:
    """The planner-style record (task_type, object, parent, ...) of an ALFRED traj_data."""
    p = traj.get("pddl_params") or {}
    return {"task_type": traj.get("task_type"), "object": p.get("object_target"), "parent": p.get("parent_target"),
            "mrecep": p.get("mrecep_target"), "sliced": p.get("object_sliced"), "toggle": p.get("toggle_target")}


def _reference(traj: dict[str, Any]) -> list[PlanStep] | None:
    try:
        return reference_plan(alfred_record(traj))
    except (PlanError, ValueError):
        return None


def _annotation(traj: dict[str, Any], index: int) -> str | None:
    anns = (traj.get("turk_annotations") or {}).get("anns") or []
    if not anns:
        return None
    return anns[min(index, len(anns) - 1)].get("task_desc")


def check_path(path: str, data_dirs: list[Path]) -> Path:
    """`path` resolved, if inside one of `data_dirs`; TaskPathRefused otherwise (nothing is read; the
    error names the path as given, never a server folder)."""
    if "\x00" in path:
        raise TaskPathRefused("the task file path holds a NUL byte", detail={"path": path[:300]})
    resolved = Path(path).expanduser().resolve()
    for root in data_dirs:
        if resolved.is_relative_to(Path(root).expanduser().resolve()):
            return resolved
    raise TaskPathRefused("the task file is outside the configured data folders", detail={"path": path[:300]})


def resolve_task(task: dict[str, Any], data_dirs: list[Path], *, seed: int = 0) -> ResolvedTask:
    kind = task.get("kind", "alfred")
    if kind == "procedural":
        try:
            spec = ProceduralSpec.model_validate(task.get("spec") or {})
        except ValueError as exc:
            raise InvalidTask("the procedural spec is not valid", detail={"errors": str(exc)[:500]}) from exc
        return ResolvedTask(ResetRequest(procedural=spec, seed=seed), None, None)
    annotation = int(task.get("annotation") or 0)
    if task.get("trajectory"):
        from robogpt_simulator.dataset import find_trajectory  # the shipped trajectories' index

        try:
            traj = find_trajectory(task["trajectory"])
        except NotFound as exc:
            raise UnknownTask(f"no shipped ALFRED trajectory {task['trajectory']!r}",
                              detail={"hint": "ids look like valid_seen/<task_folder>/<trial>"}) from exc
        return ResolvedTask(ResetRequest(trajectory_id=task["trajectory"], seed=seed), _reference(traj),
                            _annotation(traj, annotation))
    if isinstance(task.get("traj_data"), dict):  # in-process evaluation only (the API takes ids and files)
        traj = task["traj_data"]
        return ResolvedTask(ResetRequest(traj_data=traj, seed=seed), _reference(traj), _annotation(traj, annotation))
    if task.get("file"):
        path = check_path(task["file"], data_dirs)
        if not path.is_file():
            raise UnknownTask("no such task file", detail={"path": task["file"][:300]})
        if path.stat().st_size > MAX_TRAJ_BYTES:
            raise InvalidTask("the task file is too large", detail={"max_bytes": MAX_TRAJ_BYTES})
        try:
            traj = json.loads(path.read_bytes())
        except (ValueError, UnicodeDecodeError) as exc:
            raise InvalidTask("the task file is not JSON", detail={"path": task["file"][:300]}) from exc
        if not isinstance(traj, dict):
            raise InvalidTask("the task file is not a traj_data object")
        return ResolvedTask(ResetRequest(traj_data=traj, seed=seed), _reference(traj), _annotation(traj, annotation))
    raise InvalidTask("an alfred task needs a trajectory id or a file")
