"""Episode state as stored in Redis: a versioned contract shared by the orchestrator and its workers.

Written with `model_dump_json()`, read with `model_validate_json()`. `schema_version` names the
layout; `revision` counts writes and is the optimistic-concurrency token of the episode store.
"""

from __future__ import annotations

from datetime import UTC, datetime
from enum import StrEnum
from typing import Annotated, Any, Literal

from pydantic import Field

from robogpt_shared.contracts.base import Contract
from robogpt_shared.contracts.plan import PlanStep
from robogpt_shared.geometry import Pose
from robogpt_shared.kit.errors import Conflict, NotFound, ServiceError

EPISODE_SCHEMA_VERSION = 1


class EpisodeNotFound(NotFound):
    code = "episode_not_found"


class EpisodeConflict(Conflict):
    code = "episode_conflict"


class StoreSchemaMismatch(ServiceError):
    """A stored episode that is not of this schema version: reported, never misread."""

    code = "store_schema_mismatch"
    status = 500


def utcnow() -> datetime:
    return datetime.now(UTC)


class EpisodeStatus(StrEnum):
    QUEUED = "queued"
    RUNNING = "running"
    SUCCEEDED = "succeeded"
    FAILED = "failed"
    CANCELLED = "cancelled"

    @property
    def finished(self) -> bool:
        return self in (EpisodeStatus.SUCCEEDED, EpisodeStatus.FAILED, EpisodeStatus.CANCELLED)


class ReplanRecord(Contract):
    step_index: int = Field(ge=0)
    target: str
    replacement: str | None
    similarity: float


class EpisodeMetrics(Contract):
    """ALFRED's per-episode figures (see services/orchestrator for how they are computed)."""

    success: bool
    goal_conditions_met: int = Field(ge=0)
    goal_conditions_total: int = Field(ge=0)
    steps: int = Field(ge=0)
    expert_steps: int | None = Field(default=None, ge=0)
    hlp_correct: bool | None = None


class EpisodeFailure(Contract):
    code: str
    message: str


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


REFERENCE_PLANNER = "reference"  # the planner backend that is an ALFRED task's own reference plan (no planner)


class EpisodeOptions(Contract):
    planner_backend: str = Field(default="robo", min_length=1, max_length=64)
    perception_backend: Literal["gt", "learned", "ultralytics"] = "gt"  # what the perception service serves
    # how the built-in simulator draws the frames: every type in one flat colour, or textured from an
    # evaluation appearance seed of the episode's own (robogpt_shared.appearance.episode_appearance_seed)
    appearance: Literal["flat", "textured"] = "flat"
    replan: bool = True
    max_steps: int = Field(default=1000, ge=1, le=1000)
    max_failures: int = Field(default=10, ge=1, le=10)
    seed: int = Field(default=0, ge=0, le=2**31 - 1)


TaskSpec = Annotated[AlfredTask | ProceduralTask, Field(discriminator="kind")]


class EpisodeState(Contract):
    schema_version: Literal[1] = EPISODE_SCHEMA_VERSION
    episode_id: str = Field(min_length=1, max_length=128)
    revision: int = Field(default=0, ge=0)
    status: EpisodeStatus = EpisodeStatus.QUEUED
    instruction: str
    step_instructions: list[str] = Field(default_factory=list)
    task: TaskSpec
    options: EpisodeOptions = Field(default_factory=EpisodeOptions)
    plan: list[PlanStep] = Field(default_factory=list)
    step_index: int = Field(default=0, ge=0)
    steps_taken: int = Field(default=0, ge=0)
    failed_actions: int = Field(default=0, ge=0)
    replans: list[ReplanRecord] = Field(default_factory=list)
    metrics: EpisodeMetrics | None = None
    failure: EpisodeFailure | None = None
    worker: str | None = None
    attempt: int = Field(default=0, ge=0, description="how many times a worker started it (fencing token)")
    created_at: datetime = Field(default_factory=utcnow)
    updated_at: datetime = Field(default_factory=utcnow)


class StepRecord(Contract):
    """One low-level action the agent took, appended in order."""

    index: int = Field(ge=0)
    action: str
    object_id: str | None = None
    success: bool
    error_message: str | None = None
    plan_step: int | None = Field(default=None, ge=0)
    pose: Pose | None = Field(default=None, description="the agent's pose after the action (what the viewer's path "
                              "is drawn from, and what a replay is checked against)")
    at: datetime = Field(default_factory=utcnow)
