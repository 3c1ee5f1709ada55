"""Wire models of the orchestrator's episodes API."""

from __future__ import annotations

from datetime import datetime
from typing import Annotated, Any, Literal

from pydantic import Field, StringConstraints

from robogpt_shared.contracts.base import Contract
from robogpt_shared.contracts.episode import (
    EpisodeFailure,
    EpisodeMetrics,
    EpisodeStatus,
    ReplanRecord,
)
from robogpt_shared.contracts.plan import PlanStep
from robogpt_shared.kit.errors import Conflict, InvalidInput, NotFound

Instruction = Annotated[str, StringConstraints(strip_whitespace=True, min_length=1, max_length=2000)]


class AlfredTask(Contract):
    """An ALFRED trajectory: by id (`valid_seen/<task_folder>/<trial>`) or a file in a data folder."""

    kind: Literal["alfred"] = "alfred"
    trajectory: str | None = Field(default=None, min_length=1, max_length=512)
    file: str | None = Field(default=None, min_length=1, max_length=1024)
    annotation: int = Field(default=0, ge=0, le=16)


class ProceduralTask(Contract):
    """A generated episode; `spec` follows the simulator's procedural-episode contract."""

    kind: Literal["procedural"] = "procedural"
    spec: dict[str, Any]


class EpisodeOptions(Contract):
    planner_backend: str = Field(default="robo", min_length=1, max_length=64)
    perception_backend: Literal["gt", "learned"] = "gt"
    replan: bool = True
    max_steps: int = Field(default=1000, ge=1, le=1000)
    max_failures: int = Field(default=10, ge=1, le=10)
    seed: int = Field(default=0, ge=0, le=2**31 - 1)


class CreateEpisodeRequest(Contract):
    """`step_instructions`: optional step-by-step instructions, passed to the planner with the goal
    (ALFRED's "goal + step-by-step" setting, as its trajectories' `high_descs`)."""

    instruction: Instruction
    step_instructions: list[Instruction] | None = Field(default=None, max_length=64)
    task: Annotated[AlfredTask | ProceduralTask, Field(discriminator="kind")]
    options: EpisodeOptions = Field(default_factory=EpisodeOptions)


class CreateEpisodeResponse(Contract):
    episode_id: str
    status: EpisodeStatus


class EpisodeResponse(Contract):
    episode_id: str
    status: EpisodeStatus
    instruction: str
    step_instructions: list[str]
    task: dict[str, Any]
    options: dict[str, Any]
    plan: list[PlanStep]
    step_index: int
    current_subgoal: PlanStep | None
    steps_taken: int
    failed_actions: int
    replans: list[ReplanRecord]
    metrics: EpisodeMetrics | None
    failure: EpisodeFailure | None
    created_at: datetime
    updated_at: datetime


class EpisodeSummary(Contract):
    episode_id: str
    status: EpisodeStatus
    instruction: str
    steps_taken: int
    metrics: EpisodeMetrics | None
    created_at: datetime


class EpisodeListResponse(Contract):
    episodes: list[EpisodeSummary]
    next_before: datetime | None


class IdempotencyKeyReused(Conflict):
    code = "idempotency_key_reused"


class EpisodeFinished(Conflict):
    code = "episode_finished"


class TaskPathRefused(InvalidInput):
    """An ALFRED task file outside the configured data folders (never read)."""

    code = "task_path_refused"


class UnknownTask(InvalidInput):
    """The task names a trajectory or file that does not exist (422: a bad value in a valid request)."""

    code = "unknown_task"


class InvalidTask(InvalidInput):
    code = "invalid_task"


class UnknownPlannerBackend(InvalidInput):
    """`options.planner_backend` is neither `reference` nor one the planner has registered."""

    code = "unknown_planner_backend"


class PlanRejected(InvalidInput):
    """The planner produced no plan for the instruction."""

    code = "plan_rejected"
