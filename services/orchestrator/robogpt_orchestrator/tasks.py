"""What an episode's `task` names, turned into a simulator reset and (for ALFRED) a reference plan.

`alfred` tasks: a shipped trajectory id (`valid_seen/<task_folder>/<trial>`) or a `traj_data.json`
file. A file must resolve (symlinks followed) inside one of the configured data folders; anything
else is refused before a byte of it is read. `procedural` tasks pass their spec to the simulator.
What a trajectory says (its annotation, its reference plan) is read by robogpt_shared.alfred.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import TypeAdapter
from robogpt_shared import alfred
from robogpt_shared.appearance import episode_appearance_seed
from robogpt_shared.contracts.episode import AlfredTask, EpisodeOptions, ProceduralTask, TaskSpec
from robogpt_shared.contracts.orchestrator import InvalidTask, TaskPathRefused, UnknownTask
from robogpt_shared.contracts.plan import PlanStep
from robogpt_shared.contracts.simulator import ProceduralSpec, ResetRequest
from robogpt_shared.kit.errors import NotFound

MAX_TRAJ_BYTES = 16 * 1024 * 1024


@dataclass
class ResolvedTask:
    reset: ResetRequest
    reference: list[PlanStep] | None
    annotation: str | None  # the trajectory's own instruction, when it has one


def _reset(options: EpisodeOptions, **source: Any) -> ResetRequest:
    reset = ResetRequest(**source, seed=options.seed, max_steps=options.max_steps, max_failures=options.max_failures)
    if options.appearance == "textured":  # the same task and seed: the same look
        task = reset.model_dump_json(include={"trajectory_id", "traj_data", "procedural"})
        reset.appearance_seed = episode_appearance_seed(task, options.seed)
    return reset


def from_traj_data(traj: dict[str, Any], options: EpisodeOptions, annotation: int = 0,
                   trajectory_id: str | None = None) -> ResolvedTask:
    """A parsed traj_data as a task: reset by its shipped id when it has one, else by its content."""
    source = {"trajectory_id": trajectory_id} if trajectory_id else {"traj_data": traj}
    return ResolvedTask(_reset(options, **source), alfred.expert_plan(traj), alfred.annotation(traj, annotation))


_TASK = TypeAdapter(TaskSpec)


def parse_task(raw: Any) -> AlfredTask | ProceduralTask:
    """A task as stored outside the episode store (an evaluation's results line): InvalidTask if it is none."""
    try:
        return _TASK.validate_python(raw)
    except ValueError as exc:
        raise InvalidTask("the task is not an alfred or procedural task", detail={"errors": str(exc)[:500]}) from exc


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


def read_task_file(file: str, data_dirs: list[Path]) -> dict[str, Any]:
    path = check_path(file, data_dirs)
    if not path.is_file():
        raise UnknownTask("no such task file", detail={"path": file[:300]})
    if path.stat().st_size > MAX_TRAJ_BYTES:
        raise InvalidTask("the task file is too large", detail={"max_bytes": MAX_TRAJ_BYTES})
    try:
        traj = json.loads(path.read_bytes())
    except (ValueError, UnicodeDecodeError) as exc:
        raise InvalidTask("the task file is not JSON", detail={"path": file[:300]}) from exc
    if not isinstance(traj, dict):
        raise InvalidTask("the task file is not a traj_data object")
    return traj


def resolve_task(task: AlfredTask | ProceduralTask, data_dirs: list[Path],
                 options: EpisodeOptions | None = None) -> ResolvedTask:
    options = options or EpisodeOptions()
    if isinstance(task, ProceduralTask):
        try:
            spec = ProceduralSpec.model_validate(task.spec)
        except ValueError as exc:
            raise InvalidTask("the procedural spec is not valid", detail={"errors": str(exc)[:500]}) from exc
        return ResolvedTask(_reset(options, procedural=spec), None, None)
    if task.trajectory:
        try:
            traj = alfred.find_trajectory(task.trajectory)
        except NotFound as exc:
            raise UnknownTask(f"no shipped ALFRED trajectory {task.trajectory!r}",
                              detail={"hint": "ids look like valid_seen/<task_folder>/<trial>"}) from exc
        return from_traj_data(traj, options, task.annotation, trajectory_id=task.trajectory)
    if task.file:
        return from_traj_data(read_task_file(task.file, data_dirs), options, task.annotation)
    raise InvalidTask("an alfred task needs a trajectory id or a file")
