"""One simulator episode at a time for a Gymnasium env: the SimulatorService called in process
(synchronously, no HTTP), the episode's instance table, the frames decoded to arrays.

Instance table: every object of the episode gets a stable index for the episode's lifetime. At
reset the live objects are numbered 1..n in object-id order; an object that appears later (a slice)
is appended. Index 0 is "no object" (the room in the segmentation). The per-frame instance ids of
the simulator's segmentation are remapped to these indices, so one object keeps one value across
frames and `segmentation == i` is the mask of the object an action's target `i` names.

A target that names no object (index 0, an index past the table, an object that was sliced away,
an empty mask, an unparseable text command) is a failed action, as ALFRED's ThorEnv counts an
interaction whose mask hits nothing: it is still stepped through the simulator, which owns the step
and failure counts and so the truncation. `null_step` does it with the same interaction on an object
the agent cannot see, which every backend's rules fail without changing anything, and reports the
env's own reason instead of the simulator's.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from robogpt_shared.contracts.simulator import (
    INTERACT_ACTIONS,
    Action,
    GoalStatus,
    InvalidMask,
    Observation,
    ResetRequest,
    StepResult,
    UnknownObject,
)
from robogpt_shared.geometry import decode_depth, decode_rgb, decode_segmentation
from robogpt_shared.kit.errors import Unavailable

from robogpt_simulator.backends.registry import SIMULATORS
from robogpt_simulator.main import build_service
from robogpt_simulator.settings import SimulatorSettings

MAX_DEPTH = 50.0  # metres; a depth reading past it (or none: <= 0, NaN) is clipped to [0, MAX_DEPTH]


@dataclass(frozen=True)
class Frames:
    rgb: np.ndarray  # H x W x 3 uint8
    depth: np.ndarray  # H x W float32, metres
    segmentation: np.ndarray  # H x W int32, instance-table indices (0 = room)


class Session:
    """The env's link to the simulator: reset, step, the instance table and the goal progress."""

    def __init__(self, *, backend: str = "builtin", trajectories_dir: str | None = None, frame_size: int = 300,
                 max_steps: int = 1000, max_failures: int = 10, render: bool = True, max_objects: int = 256) -> None:
        entry = SIMULATORS.entry(backend)  # UnknownBackendName (a ValueError) for a name no backend has
        reason = entry.reason()
        if reason:  # what the simulator would answer at the first reset, said at construction
            raise Unavailable(f"simulator backend {backend!r} is not available here ({reason}); "
                              f"install robogpt-simulator[{backend}] on a host that can run it (docs/simulator.md)",
                              detail={"backend": backend})
        settings = SimulatorSettings(backend=backend, max_episodes=2,
                                     **({"trajectories_dir": trajectories_dir} if trajectories_dir else {}))
        self.service = build_service(settings)
        self.trajectories_dir = settings.trajectories_dir
        self.frame_size, self.max_steps, self.max_failures = frame_size, max_steps, max_failures
        self.render, self.max_objects = render, max_objects
        self.episode_id: str | None = None
        self.goal_text = ""
        self.table: dict[int, tuple[str, str]] = {}  # index -> (object_id, object_type)
        self.index: dict[str, int] = {}  # object_id -> index
        self.observation: Observation | None = None
        self.status: GoalStatus | None = None
        self.initial: GoalStatus | None = None
        self.last: StepResult | None = None

    # ---- lifecycle --------------------------------------------------------------------------
    def reset(self, source: dict[str, Any], seed: int) -> Observation:
        """`source`: {"trajectory_id": ...} or {"traj_data": {...}} (or {"procedural": ...})."""
        self.close_episode()
        request = ResetRequest(**source, seed=seed, render=self.render, frame_size=self.frame_size,
                               max_steps=self.max_steps, max_failures=self.max_failures)
        response = self.service.reset(request)
        self.episode_id = response.episode_id
        self.goal_text = (response.goal_text or "").strip()
        self.table, self.index = {}, {}
        self._refresh_table()
        self.observation, self.last = response.observation, None
        self.status = self.initial = self.service.goal(self.episode_id).status
        return self.observation

    def close_episode(self) -> None:
        if self.episode_id is not None:
            try:
                self.service.close(self.episode_id)
            except Exception:  # noqa: BLE001 - its lease ran out: gone already
                pass
            self.episode_id = None

    # ---- stepping ---------------------------------------------------------------------------
    def step(self, action: Action) -> StepResult:
        """One simulator step. A target the simulator cannot name (an unknown or removed id, an
        empty mask) becomes a counted failed action (`null_step`)."""
        try:
            result = self.service.step(self._require(), action)
        except (UnknownObject, InvalidMask) as exc:  # rejected before anything changed
            return self.null_step(action.action, exc.message)
        return self._after(result)

    def null_step(self, name: str, why: str) -> StepResult:
        """A failed `name` (an interaction; PickupObject for anything else) that the simulator counts."""
        eid = self._require()
        name = name if name in INTERACT_ACTIONS else "PickupObject"
        hidden = [o for o in self.service.state(eid).objects if not o.visible and not o.is_picked_up]
        if not hidden:  # every object of the scene in view and in reach: no way to fail an interaction
            raise RuntimeError(f"cannot record a failed {name}: every object is visible ({why})")
        oid = hidden[0].object_id
        action = (Action(action=name, receptacle_object_id=oid) if name == "PutObject"
                  else Action(action=name, object_id=oid))
        result = self.service.step(eid, action)
        if result.action_success:  # an interaction on an unseen object: every backend fails it
            raise RuntimeError(f"{name} on the unseen {oid} succeeded")
        return self._after(result.model_copy(update={"error_message": why}))

    def _after(self, result: StepResult) -> StepResult:
        self.observation, self.status, self.last = result.observation, result.goal, result
        seen = {o.object_id for o in result.observation.visible_objects}
        if result.observation.frames is not None:
            seen |= set(result.observation.frames.instance_ids.values())
        if seen - self.index.keys():  # a new object (a slice): number it
            self._refresh_table()
        return result

    def _refresh_table(self) -> None:
        objects = self.service.state(self._require()).objects
        for o in sorted(objects, key=lambda o: o.object_id):
            if o.object_id not in self.index:
                n = len(self.table) + 1
                if n >= self.max_objects:
                    raise RuntimeError(f"the episode has more than {self.max_objects - 1} objects; "
                                       "make the env with a larger max_objects")
                self.table[n] = (o.object_id, o.object_type)
                self.index[o.object_id] = n

    def _require(self) -> str:
        if self.episode_id is None:
            raise RuntimeError("no episode: call reset first")
        return self.episode_id

    # ---- reading ----------------------------------------------------------------------------
    def frames(self) -> Frames:
        obs = self.observation
        if obs is None or obs.frames is None:
            raise RuntimeError("no frames: the episode was reset without rendering")
        f = obs.frames
        shape = (f.height, f.width)
        depth = np.nan_to_num(decode_depth(f.depth, shape), nan=0.0, posinf=MAX_DEPTH, neginf=0.0)
        raw = decode_segmentation(f.segmentation, shape).astype(np.int64)
        lut = np.zeros(int(raw.max()) + 1, dtype=np.int32)
        for key, oid in f.instance_ids.items():
            if int(key) < lut.size:
                lut[int(key)] = self.index.get(oid, 0)
        return Frames(rgb=np.ascontiguousarray(decode_rgb(f.rgb, shape), dtype=np.uint8),
                      depth=np.clip(depth, 0.0, MAX_DEPTH).astype(np.float32),
                      segmentation=lut[raw])

    def pose(self) -> np.ndarray:
        p = self.observation.pose
        return np.array([p.x, p.z, p.rotation % 360.0, p.horizon], dtype=np.float32)

    def info(self) -> dict[str, Any]:
        """What every step returns beside the observation (fresh objects on every call)."""
        status, last, obs = self.status, self.last, self.observation
        held = obs.held_object
        return {
            "goal": self.goal_text,
            "objects": dict(self.table),
            "held_object": held,
            "held_index": self.index.get(held, 0) if held else 0,
            "action_success": True if last is None else last.action_success,
            "error": "" if last is None else last.error_message,
            "goal_conditions_satisfied": status.satisfied_conditions,
            "goal_conditions_total": status.total_conditions,
            "goal_conditions_at_reset": self.initial.satisfied_conditions,
            "success": status.success,
            "steps": 0 if last is None else last.steps,
            "failures": 0 if last is None else last.failures,
        }

    def close(self) -> None:
        self.close_episode()
