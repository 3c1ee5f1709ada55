"""Wire models of the orchestrator's episode viewer (services/orchestrator/robogpt_orchestrator/web).

An episode is replayed, not stored frame by frame: `ReplayResponse` carries what the viewer page
draws from (the episode's state and its step records, each with the agent's pose after the step);
`FrameInfo` describes step k of a replay (k = 0 after the reset, k = n after the n-th action), whose
images are served as PNG beside it. Evaluations are the `--out` folders of `robogpt eval episodes`.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field

from robogpt_shared.contracts.base import Contract
from robogpt_shared.contracts.episode import EpisodeFailure, EpisodeMetrics, EpisodeStatus, ReplanRecord, StepRecord
from robogpt_shared.geometry import Pose
from robogpt_shared.kit.errors import Conflict, NotFound


class FrameNotReady(Conflict):
    """Step k has not been taken yet (or the episode has not reached the simulator)."""

    code = "frame_not_ready"


class EvaluationNotFound(NotFound):
    code = "evaluation_not_found"


class ReplayDiverged(Conflict):
    """Replaying the recorded actions did not reproduce the recorded poses."""

    code = "replay_diverged"


class ReplayEpisode(Contract):
    """What the viewer shows of an episode, from the episode store or from an evaluation's results."""

    source: Literal["episode", "evaluation"]
    episode_id: str
    status: EpisodeStatus
    instruction: str
    task: dict[str, Any]
    options: dict[str, Any]
    plan: list[str] = Field(description="the plan's steps as text, e.g. 'Navigate Desk'")
    step_index: int = Field(ge=0, description="the plan step being worked on (the last one when finished)")
    steps_taken: int = Field(ge=0)
    failed_actions: int = Field(ge=0)
    replans: list[ReplanRecord]
    metrics: EpisodeMetrics | None
    failure: EpisodeFailure | None
    live: bool = Field(description="true while the episode runs: its events stream from /episodes/{id}/events")


class ReplayResponse(Contract):
    episode: ReplayEpisode
    steps: list[StepRecord]
    frames: str = Field(description="URL prefix of the frames: {frames}/{k}.json, {frames}/{k}/rgb.png, ...")


class KnownObject(Contract):
    """An object the agent has seen by step k (the simulator's visible objects, as in the gt setting)."""

    object_id: str
    object_type: str
    x: float
    z: float
    first_seen: int = Field(ge=0, description="the step at which it was first visible")


class FrameInfo(Contract):
    step: int = Field(ge=0)
    steps_available: int = Field(ge=0, description="how many actions are recorded (frames 0..n exist)")
    pose: Pose
    held_object: str | None
    action: StepRecord | None = Field(description="the action that led to this frame (null for frame 0)")
    visible: list[str] = Field(description="object ids visible in this frame")
    known: list[KnownObject]
    diverged_at: int | None = Field(description="the first step whose replayed pose differs from the recorded one")
    images: dict[str, str] = Field(description="view name (rgb, depth, segmentation) -> PNG URL")


class EvaluationSummary(Contract):
    name: str
    episodes: int = Field(ge=0)
    ablations: list[str]
    table: dict[str, dict[str, Any]] = Field(description="table.json: ablation -> {sr, gc, plwsr, plwgc, hlp_acc, n, ...}")


class EvaluationListResponse(Contract):
    evaluations: list[EvaluationSummary]


class EvaluationEpisode(Contract):
    index: int = Field(ge=0, description="the line of results.jsonl (0-based): its replay is /evaluations/{name}/episodes/{index}/view")
    key: str
    ablation: str
    status: str
    failure: str | None
    metrics: EpisodeMetrics | None
    replans: int = Field(ge=0)
    replayable: bool = Field(description="the line records the task and the actions a replay needs")


class EvaluationResponse(EvaluationSummary):
    chart: str | None = Field(description="URL of table.png, when the folder has one")
    rows: list[EvaluationEpisode]
