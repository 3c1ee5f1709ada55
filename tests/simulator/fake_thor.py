"""A fake `ai2thor.controller.Controller` for the adapter's tests, answering THOR's dict commands from
the built-in simulator's world (so the adapter's mapping is exercised end to end without Unity)."""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from robogpt_shared.contracts.simulator import Action, ResetRequest
from robogpt_shared.geometry import Camera
from robogpt_simulator.backends.builtin import BuiltinSimulator
from robogpt_simulator.render import render_frames
from robogpt_simulator.visibility import visibility


@dataclass
class FakeEvent:
    metadata: dict[str, Any]
    frame: np.ndarray
    depth_frame: np.ndarray
    instance_segmentation_frame: np.ndarray
    color_to_object_id: dict[tuple[int, int, int], str] = field(default_factory=dict)


class FakeController:
    def __init__(self, width: int = 300, height: int = 300) -> None:
        self.camera = Camera(width, height)
        self.calls: list[dict[str, Any]] = []
        self.sim: BuiltinSimulator | None = None
        self.stopped = False

    def reset(self, scene: str) -> None:
        self.scene, self.poses, self.toggles, self.dirty, self.sim = scene, [], [], False, None

    def stop(self) -> None:
        self.stopped = True

    def step(self, cmd: dict[str, Any]) -> FakeEvent:
        self.calls.append(copy.deepcopy(cmd))
        name = cmd["action"]
        ok, msg = True, ""
        if name == "SetObjectPoses":
            self.poses = cmd["objectPoses"]
        elif name == "SetObjectToggles":
            self.toggles = cmd["objectToggles"]
        elif name == "SetStateOfAllObjects":
            self.dirty = self.dirty or cmd.get("StateChange") == "CanBeDirty"
        elif name == "TeleportFull" and self.sim is None:
            traj = {"task_type": "pick_and_place_simple", "pddl_params": {},
                    "scene": {"floor_plan": self.scene, "object_poses": self.poses, "object_toggles": self.toggles,
                              "dirty_and_empty": self.dirty, "init_action": cmd}}
            self.sim = BuiltinSimulator(render=False)
            self.sim.reset(options=ResetRequest(traj_data=traj, render=False))
        elif name == "TeleportFull":
            self.sim.episode.world.agent.horizon = int(cmd["horizon"])
        elif name != "Initialize":
            action = Action(action=name, object_id=cmd.get("objectId") if name != "PutObject" else None,
                            receptacle_object_id=cmd.get("receptacleObjectId"))
            target, recep, named = self.sim._validate(action)
            ok, msg = self.sim._apply(name, target, recep, named)
        return self._event(ok, msg)

    def _event(self, ok: bool, msg: str) -> FakeEvent:
        if self.sim is None:
            blank = np.zeros((self.camera.height, self.camera.width), dtype=np.float32)
            return FakeEvent({"lastActionSuccess": ok, "errorMessage": msg, "objects": []}, blank, blank, blank)
        world = self.sim.episode.world
        vis = visibility(world, self.camera)
        objects = [{
            "objectId": o.object_id, "objectType": o.object_type,
            "position": dict(zip("xyz", o.position)), "parentReceptacles": [o.parent] if o.parent else None,
            "receptacleObjectIds": list(o.children) or None, "visible": vis.get(o.object_id, (False, 0))[0],
            "distance": vis.get(o.object_id, (False, 0.0))[1], "pickupable": o.pickupable,
            "receptacle": o.receptacle, "openable": o.openable, "isOpen": o.is_open,
            "toggleable": o.toggleable, "isToggled": o.is_toggled, "sliceable": o.sliceable,
            "isSliced": o.is_sliced, "isDirty": o.is_dirty, "isPickedUp": o.object_id == world.held,
        } for o in world.live()]
        a = world.agent
        meta = {"lastActionSuccess": ok, "errorMessage": msg, "objects": objects,
                "agent": {"position": {"x": a.x, "y": a.camera_height - 0.675, "z": a.z},
                          "rotation": {"x": 0, "y": a.rotation, "z": 0}, "cameraHorizon": a.horizon},
                "inventoryObjects": [{"objectId": world.held}] if world.held else []}
        rgb, depth, seg, ids = render_frames(world, self.camera)
        colours = {i: ((i * 37) % 256, (i * 91) % 256, (i * 53 + 1) % 256) for i in ids}
        seg_rgb = np.zeros((*seg.shape, 3), dtype=np.uint8)
        for i, c in colours.items():
            seg_rgb[seg == i] = c
        return FakeEvent(meta, rgb, depth, seg_rgb, {c: ids[i] for i, c in colours.items()})
