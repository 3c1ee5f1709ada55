"""`RoboGPT/ALFRED-v0`: an ALFRED episode of the RoboGPT simulator as a Gymnasium `Env`.

    env = gymnasium.make("robogpt_simulator.gym:RoboGPT/ALFRED-v0", trajectory="valid_seen/<task>/<trial>",
                         render_mode="rgb_array")

Observation (`Dict`), H = W = `frame_size`:
    rgb           Box(0, 255, (H, W, 3), uint8)
    depth         Box(0, MAX_DEPTH, (H, W), float32)     planar depth, metres
    segmentation  Box(0, max_objects - 1, (H, W), int32)  instance-table index per pixel, 0 = room
    pose          Box(float32, (4,))                      x, z (metres), rotation (yaw, degrees, 0 = +z,
                                                          clockwise), horizon (degrees, + = down)
Action (`Dict`):
    action  Discrete(13): ACTIONS[i] = MoveAhead, RotateLeft, RotateRight, LookUp, LookDown,
            PickupObject, PutObject, OpenObject, CloseObject, ToggleObjectOn, ToggleObjectOff,
            SliceObject, Stop (the simulator contract's list, `AlfredEnv.ACTIONS`)
    target  target="index" (default): Discrete(max_objects), the instance-table index of the object
            (PutObject: the receptacle); target="mask": Box(0, 1, (H, W), uint8), non-zero pixels
            select the object as ALFRED's ThorEnv does (the visible instance with the best IoU with
            the mask, the held object excluded). Ignored by the navigation actions and Stop.
A target that names no object (0, past the table, an empty mask) is a failed action (counted).

info: goal (text), objects ({index: (object_id, object_type)}, the instance table), held_object,
held_index, action_success, error, goal_conditions_satisfied / _total / _at_reset, success, steps,
failures, trajectory_id. Reward, terminated and truncated: robogpt_simulator.gym.base.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from robogpt_shared.contracts.simulator import ACTIONS, NAV_ACTIONS, Action
from robogpt_shared.geometry import encode_segmentation

from robogpt_simulator.gym.base import AlfredBase
from robogpt_simulator.gym.session import MAX_DEPTH

POSE_LOW = np.array([-100.0, -100.0, 0.0, -90.0], dtype=np.float32)
POSE_HIGH = np.array([100.0, 100.0, 360.0, 90.0], dtype=np.float32)
TARGETS = ("index", "mask")


class AlfredEnv(AlfredBase):
    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}
    ACTIONS = ACTIONS

    def __init__(self, trajectory: str | dict[str, Any] | None = None, *, split: str | None = None,
                 backend: str = "builtin", frame_size: int = 300, max_steps: int = 1000, max_failures: int = 10,
                 target: str = "index", max_objects: int = 256, render_mode: str | None = None,
                 trajectories_dir: str | None = None) -> None:
        if target not in TARGETS:
            raise ValueError(f"target must be one of {TARGETS}, not {target!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or one of {self.metadata['render_modes']}")
        super().__init__(trajectory, split=split, backend=backend, frame_size=frame_size, max_steps=max_steps,
                         max_failures=max_failures, max_objects=max_objects, render=True,
                         trajectories_dir=trajectories_dir)
        self.target, self.render_mode = target, render_mode
        h = w = frame_size
        self.observation_space = spaces.Dict({
            "rgb": spaces.Box(0, 255, (h, w, 3), np.uint8),
            "depth": spaces.Box(0.0, MAX_DEPTH, (h, w), np.float32),
            "segmentation": spaces.Box(0, max_objects - 1, (h, w), np.int32),
            "pose": spaces.Box(POSE_LOW, POSE_HIGH, dtype=np.float32),
        })
        target_space = spaces.Discrete(max_objects) if target == "index" else spaces.Box(0, 1, (h, w), np.uint8)
        self.action_space = spaces.Dict({"action": spaces.Discrete(len(ACTIONS)), "target": target_space})
        self._rgb: np.ndarray | None = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        self._begin(seed, options)
        return self._observe(), self._info()

    def step(self, action: dict[str, Any]):
        name = ACTIONS[int(action["action"])]
        if name in NAV_ACTIONS or name == "Stop":
            result = self.session.step(Action(action=name))
        elif self.target == "index":
            result = self._by_index(name, int(action["target"]))
        else:
            result = self._by_mask(name, np.asarray(action["target"]))
        reward, terminated, truncated, info = self._outcome(result)
        return self._observe(), reward, terminated, truncated, info

    def _by_index(self, name: str, index: int):
        entry = self.session.table.get(index)
        if entry is None:
            return self.session.null_step(name, f"target {index} names no object of this episode")
        return self.session.step(_interaction(name, object_id=entry[0]))

    def _by_mask(self, name: str, mask: np.ndarray):
        if mask.shape != (self.frame_size, self.frame_size):
            raise ValueError(f"a mask target is {self.frame_size}x{self.frame_size}, not {mask.shape}")
        if not mask.any():
            return self.session.null_step(name, "the mask selects no pixel")
        return self.session.step(_interaction(name, mask=encode_segmentation((mask > 0).astype(np.uint8))))

    def _observe(self) -> dict[str, np.ndarray]:
        frames = self.session.frames()
        self._rgb = frames.rgb
        return {"rgb": frames.rgb, "depth": frames.depth, "segmentation": frames.segmentation,
                "pose": np.clip(self.session.pose(), POSE_LOW, POSE_HIGH)}

    def render(self) -> np.ndarray | None:
        """render_mode="rgb_array": the last RGB frame (H x W x 3 uint8, a copy); else None."""
        if self.render_mode != "rgb_array" or self._rgb is None:
            return None
        return self._rgb.copy()


def _interaction(name: str, *, object_id: str | None = None, mask: str | None = None) -> Action:
    """`name` on a target; PutObject's target is the receptacle."""
    if name == "PutObject":
        return Action(action=name, receptacle_object_id=object_id, mask=mask)
    return Action(action=name, object_id=object_id, mask=mask)
