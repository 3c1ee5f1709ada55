"""Wire types of the simulator service (services/simulator) and its errors.

Gymnasium's lifecycle with AI2-THOR's vocabulary: `reset` returns an `Observation`, `step(Action)`
returns a `StepResult` with `action_success` / `error_message` (a failed physical action is data) and
`terminated` (the agent said Stop) / `truncated` (the reset's `max_steps` steps or `max_failures`
failed actions: ALFRED's 1000 and 10, by default and at most). A malformed action raises
`InvalidAction` (422). Frames travel as base64 (PNG for RGB and 16-bit instance segmentation,
little-endian float32 metres for depth) per robogpt_shared.geometry.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import ConfigDict, Field

from robogpt_shared.contracts.base import Contract
from robogpt_shared.contracts.episode import EpisodeNotFound  # noqa: F401 - one class for the one code
from robogpt_shared.geometry import Pose
from robogpt_shared.kit.errors import Conflict, InvalidInput, NotFound, PayloadTooLarge, Unavailable

NAV_ACTIONS = ("MoveAhead", "RotateLeft", "RotateRight", "LookUp", "LookDown")
INTERACT_ACTIONS = (
    "PickupObject", "PutObject", "OpenObject", "CloseObject", "ToggleObjectOn", "ToggleObjectOff", "SliceObject",
)
ACTIONS = (*NAV_ACTIONS, *INTERACT_ACTIONS, "Stop")


# ---- errors -------------------------------------------------------------------------------------
class InvalidAction(InvalidInput):
    code = "invalid_action"


class InvalidMask(InvalidInput):
    code = "invalid_mask"


class MaskTooLarge(PayloadTooLarge):
    code = "mask_too_large"


class UnknownObject(NotFound):
    code = "unknown_object"


class UnknownScene(NotFound):
    code = "unknown_scene"


class UnknownTrajectory(NotFound):
    code = "unknown_trajectory"


class CorruptTrajectory(InvalidInput):
    code = "corrupt_trajectory"


class InvalidReset(InvalidInput):
    code = "invalid_reset"


class InvalidProceduralSpec(InvalidInput):
    code = "invalid_procedural_spec"


class EpisodeNotStarted(Conflict):
    code = "episode_not_started"


class EpisodeOver(Conflict):
    code = "episode_over"


class AtCapacity(Unavailable):
    """Every episode slot holds a live, leased episode: none is evicted; retry after Retry-After."""

    code = "at_capacity"


# ---- actions and observations --------------------------------------------------------------------
class Action(Contract):
    """One AI2-THOR action. Interactions name their target by `object_id` or by `mask`.

    PutObject: `receptacle_object_id` (or `mask`) is where to put; `object_id`, if given, must be the
    held object. `mask`: base64 PNG of the frame's size, non-zero pixels = the target (ALFRED picks
    the visible instance with the best IoU, ignoring the held object).
    """

    action: str = Field(description="one of " + ", ".join(ACTIONS))
    object_id: str | None = Field(None, max_length=200)
    receptacle_object_id: str | None = Field(None, max_length=200)
    mask: str | None = None


class ObjectState(Contract):
    object_id: str
    object_type: str
    position: tuple[float, float, float]
    parent_receptacle: str | None
    receptacle_object_ids: list[str]
    visible: bool
    distance: float = Field(description="horizontal metres from the agent to the object's box (AI2-THOR 2.1 reach)")
    pickupable: bool
    receptacle: bool
    openable: bool
    is_open: bool
    toggleable: bool
    is_toggled: bool
    sliceable: bool
    is_sliced: bool
    is_hot: bool
    is_cold: bool
    is_clean: bool
    is_dirty: bool
    is_picked_up: bool


class Frames(Contract):
    width: int
    height: int
    rgb: str = Field(description="base64 PNG, RGB")
    depth: str = Field(description="base64 little-endian float32, metres, planar depth")
    segmentation: str = Field(description="base64 16-bit PNG of instance ids; 0 = background")
    instance_ids: dict[str, str] = Field(description="segmentation id (as text) -> objectId")


class Observation(Contract):
    episode_id: str
    step: int
    pose: Pose
    held_object: str | None
    visible_objects: list[ObjectState]
    frames: Frames | None = None


class GoalSpec(Contract):
    """A task goal. `alfred`: ALFRED's conditions for `task_type` (env/tasks.py); the others are new."""

    kind: Literal["alfred", "n_in_receptacle", "fetch_from_container", "compound"]
    task_type: str | None = None
    object_type: str | None = None
    parent_type: str | None = None
    mrecep_type: str | None = None
    toggle_type: str | None = None
    sliced: bool = False
    count: int = Field(1, ge=1, le=10)
    container_type: str | None = None
    parts: list[GoalSpec] = Field(default_factory=list, max_length=5)


class GoalStatus(Contract):
    success: bool
    satisfied_conditions: int
    total_conditions: int
    goal_condition_fraction: float


class StepResult(Contract):
    observation: Observation
    action_success: bool
    error_message: str
    terminated: bool
    truncated: bool
    steps: int
    failures: int
    goal: GoalStatus


# ---- requests / responses -----------------------------------------------------------------------
class ProceduralSpec(Contract):
    """An episode ALFRED lacks, built on a floor plan.

    hidden_in_container: an `object_type` placed inside a closed `container_type`; goal: hold it.
    n_objects: `count` (3-5) instances of `object_type` in the scene; goal: all of them in `parent_type`.
    no_appliance: the floor plan with every `remove_type` (Microwave, SinkBasin, ...) taken out;
        goal from `task_type`/`object_type`/`parent_type` (ALFRED's conditions).
    compound: the goals of `parts` (each a ProceduralSpec without its own floor plan), in order.
    """

    kind: Literal["hidden_in_container", "n_objects", "no_appliance", "compound"]
    floor_plan: str = Field(max_length=20)
    object_type: str | None = Field(None, max_length=40)
    container_type: str | None = Field(None, max_length=40)
    parent_type: str | None = Field(None, max_length=40)
    task_type: str | None = Field(None, max_length=60)
    remove_type: list[str] = Field(default_factory=list, max_length=5)
    count: int = Field(1, ge=1, le=5)
    parts: list[ProceduralSpec] = Field(default_factory=list, max_length=4)


class ResetRequest(Contract):
    """Exactly one source: a shipped ALFRED trajectory id, an uploaded traj_data.json, or a spec."""

    model_config = ConfigDict(json_schema_extra={"examples": [
        {"trajectory_id": "valid_seen/pick_and_place_simple-SoapBottle-None-Cabinet-414/trial_T20190908_110131_524518",
         "seed": 0, "render": True, "frame_size": 300, "max_steps": 1000, "max_failures": 10}]})

    trajectory_id: str | None = Field(None, max_length=300)
    traj_data: dict[str, Any] | None = None
    procedural: ProceduralSpec | None = None
    seed: int | None = Field(None, ge=0, le=2**32 - 1)
    render: bool = True
    frame_size: int = Field(300, ge=32, le=600)
    # None: every object type in one flat colour; a seed: the textured look drawn from it (materials,
    # light, camera; the built-in simulator's appearance.py says which seeds are train / valid / eval)
    appearance_seed: int | None = Field(None, ge=0, le=2**32 - 1)
    # the episode's limits (the simulator alone enforces them): ALFRED's 1000 steps and 10 failed
    # actions at most; past either the episode is truncated and a further step is EpisodeOver
    max_steps: int = Field(1000, ge=1, le=1000)
    max_failures: int = Field(10, ge=1, le=10)


class ResetResponse(Contract):
    episode_id: str
    scene: str
    goal: GoalSpec
    goal_text: str | None
    expert_path_length: int | None
    observation: Observation


class StepRequest(Contract):
    model_config = ConfigDict(json_schema_extra={"examples": [
        {"action": {"action": "PickupObject", "object_id": "Towel|-00.11|+01.51|+01.94"}}]})

    action: Action


class StateResponse(Contract):
    episode_id: str
    scene: str
    steps: int
    failures: int
    terminated: bool
    truncated: bool
    pose: Pose
    held_object: str | None
    objects: list[ObjectState]


class GoalResponse(Contract):
    episode_id: str
    goal: GoalSpec
    status: GoalStatus
    expert_path_length: int | None
    steps: int


class TrajectoryListResponse(Contract):
    split: str
    ids: list[str]
