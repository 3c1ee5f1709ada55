"""Wire models of the orchestrator's episodes API."""

from __future__ import annotations

from datetime import datetime
from typing import Annotated

from pydantic import ConfigDict, Field, StringConstraints

from robogpt_shared.contracts.base import Contract
from robogpt_shared.contracts.episode import (  # noqa: F401 - the task and options models are the API's too
    AlfredTask,
    EpisodeFailure,
    EpisodeMetrics,
    EpisodeOptions,
    EpisodeStatus,
    ProceduralTask,
    ReplanRecord,
    TaskSpec,
)
from robogpt_shared.contracts.plan import PlanStep
from robogpt_shared.kit.errors import Conflict, InvalidInput

Instruction = Annotated[str, StringConstraints(strip_whitespace=True, min_length=1, max_length=2000)]


class CreateEpisodeRequest(Contract):
    """`step_instructions`: optional step-by-step instructions, passed to the planner with the goal
    (ALFRED's "goal + step-by-step" setting, as its trajectories' `high_descs`)."""

    model_config = ConfigDict(json_schema_extra={"examples": [
        {"instruction": "Move a bottle from the counter to the drawer.",
         "task": {"kind": "alfred",
                  "trajectory": "valid_seen/pick_and_place_simple-SoapBottle-None-Cabinet-414/trial_T20190908_110131_524518",
                  "annotation": 0},
         "options": {"planner_backend": "robo", "perception_backend": "gt", "replan": True}}]})

    instruction: Instruction
    step_instructions: list[Instruction] | None = Field(default=None, max_length=64)
    task: TaskSpec
    options: EpisodeOptions = Field(default_factory=EpisodeOptions)


class CreateEpisodeResponse(Contract):
    episode_id: str
    status: EpisodeStatus


class EpisodeResponse(Contract):
    episode_id: str
    status: EpisodeStatus
    instruction: str
    step_instructions: list[str]
    task: TaskSpec
    options: EpisodeOptions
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


class PerceptionBackendUnavailable(InvalidInput):
    """The episode asks for a perception backend the stack's perception service does not serve (over
    HTTP it serves one, its PERCEPTION_BACKEND): refused, never silently run on another."""

    code = "perception_backend_unavailable"


class PlanRejected(InvalidInput):
    """The planner produced no plan for the instruction."""

    code = "plan_rejected"
