"""The same Simulator interface over AI2-THOR (`ai2thor.controller.Controller`, optional extra).

Scene restore follows ALFRED's ThorEnv: reset(FloorPlanN), Initialize (grid 0.25, cameraY 0.75,
visibilityDistance 1.5, all image modes), SetObjectPoses, SetStateOfAllObjects (dirty_and_empty),
SetObjectToggles, TeleportFull. LookUp/LookDown are TeleportFull with horizon +-15 as ALFRED does.
Heat / cool / clean are tracked as ThorEnv.update_states does; goal conditions run on a World view of
THOR's metadata (goals.py), so both backends score alike. Runs on a host with a GPU and an X server
(docs/simulator.md); unit-tested here with a fake controller.
"""

from __future__ import annotations

import uuid
from collections.abc import Callable
from typing import Any

import numpy as np
from robogpt_shared.contracts.simulator import (
    NAV_ACTIONS,
    Action,
    EpisodeNotStarted,
    Frames,
    GoalStatus,
    InvalidReset,
    ObjectState,
    Observation,
    ResetRequest,
    StateResponse,
    StepResult,
    UnknownObject,
)
from robogpt_shared.geometry import Camera, Pose, encode_depth, encode_rgb, encode_segmentation
from robogpt_shared.kit.errors import Unavailable

from robogpt_simulator import goals
from robogpt_simulator.actions import check_action
from robogpt_simulator.backends.base import EpisodeInfo
from robogpt_simulator.backends.limits import EpisodeLimits, LimitCounters
from robogpt_shared.alfred import DEFAULT_DIR, find_trajectory
from robogpt_simulator.episode import AGENT_EYE_OFFSET, episode_from_traj
from robogpt_simulator.masks import decode_mask
from robogpt_simulator.scene import load_floor_plan
from robogpt_simulator.world import Agent, World, new_object


def default_controller(width: int, height: int) -> Any:
    try:
        from ai2thor.controller import Controller
    except ImportError as exc:  # the optional extra is not installed
        raise Unavailable("the ai2thor backend needs `pip install robogpt-simulator[ai2thor]`") from exc
    return Controller(quality="MediumCloseFitShadows", width=width, height=height)


class ThorSimulator(LimitCounters):
    name = "ai2thor"

    def __init__(self, *, trajectories_dir: str = str(DEFAULT_DIR), episode_id: str | None = None,
                 controller_factory: Callable[[int, int], Any] = default_controller) -> None:
        self.trajectories_dir = trajectories_dir
        self.episode_id = episode_id
        self._factory = controller_factory
        self._controller: Any = None
        self._event: Any = None
        self._info: EpisodeInfo | None = None
        self._goal = None
        self.heated: set[str] = set()
        self.cooled: set[str] = set()
        self.cleaned: set[str] = set()
        self.limits = EpisodeLimits()
        self.render = True
        self.camera = Camera()
        self._scene = ""

    # ---- lifecycle --------------------------------------------------------------------------
    def reset(self, seed: int | None = None, options: ResetRequest | None = None) -> Observation:
        opts = options or ResetRequest()
        if opts.procedural is not None:
            raise InvalidReset("procedural episodes need the builtin backend")
        if (opts.trajectory_id is None) == (opts.traj_data is None):
            raise InvalidReset("reset needs exactly one of trajectory_id, traj_data")
        raw = find_trajectory(opts.trajectory_id, self.trajectories_dir) if opts.trajectory_id else opts.traj_data
        episode = episode_from_traj(raw, source=opts.trajectory_id or "upload")  # validates the file
        scene = raw["scene"]
        if self._controller is None:
            self._controller = self._factory(opts.frame_size, opts.frame_size)
        c = self._controller
        c.reset(scene["floor_plan"])
        c.step({"action": "Initialize", "gridSize": 0.25, "cameraY": 0.75, "renderImage": True, "renderDepthImage": True,
                    "renderClassImage": True, "renderObjectImage": True, "visibilityDistance": 1.5, "makeAgentsVisible": False})
        c.step({"action": "SetObjectPoses", "objectPoses": scene["object_poses"]})
        if scene.get("dirty_and_empty"):
            c.step({"action": "SetStateOfAllObjects", "StateChange": "CanBeDirty", "forceAction": True})
            c.step({"action": "SetStateOfAllObjects", "StateChange": "CanBeFilled", "forceAction": False})
        c.step({"action": "SetObjectToggles", "objectToggles": scene.get("object_toggles", [])})
        self._event = c.step(dict(scene["init_action"]))
        self.heated, self.cooled, self.cleaned = set(), set(), set()
        self.limits = EpisodeLimits(max_steps=opts.max_steps, max_failures=opts.max_failures)
        self.render, self.camera, self._scene = opts.render, Camera(opts.frame_size, opts.frame_size), episode.scene
        self._goal = episode.goal
        self._info = EpisodeInfo(self.episode_id or uuid.uuid4().hex, episode.scene, episode.goal,
                                 episode.goal_text, episode.expert_path_length)
        return self._observe()

    def close(self) -> None:
        if self._controller is not None and hasattr(self._controller, "stop"):
            self._controller.stop()
        self._controller = None

    @property
    def info(self) -> EpisodeInfo | None:
        """The current episode's id, scene, goal and expert path length (None before a reset)."""
        return self._info

    def _require(self) -> Any:
        if self._event is None:
            raise EpisodeNotStarted("no episode: call reset first")
        return self._event

    # ---- stepping ---------------------------------------------------------------------------
    def _objects(self) -> dict[str, dict[str, Any]]:
        return {o["objectId"]: o for o in self._require().metadata["objects"]}

    def _held(self) -> str | None:
        inv = self._require().metadata.get("inventoryObjects") or []
        return inv[0]["objectId"] if inv else None

    def step(self, action: Action) -> StepResult:
        self._require()
        self.limits.check_open()
        check_action(action)
        objects = self._objects()
        for oid in (action.object_id, action.receptacle_object_id):
            if oid is not None and oid not in objects:
                raise UnknownObject(f"no object {oid!r} in this episode", detail={"object_id": oid})
        target = action.receptacle_object_id if action.action == "PutObject" else action.object_id
        ok, msg = True, ""
        if action.mask is not None:
            target = self._from_mask(decode_mask(action.mask, self.camera))
            if target is None:
                ok, msg = False, "Bad interact mask: no visible object under the mask"
        if ok and action.action != "Stop":
            ok, msg = self._thor(action.action, target)
        self.limits.record(ok, stop=action.action == "Stop")
        return StepResult(observation=self._observe(), action_success=ok, error_message=msg,
                          terminated=self.terminated, truncated=self.truncated, steps=self.steps,
                          failures=self.failures, goal=self.goal_status())

    def _thor(self, name: str, target: str | None) -> tuple[bool, str]:
        agent = self._require().metadata["agent"]
        if name in ("LookUp", "LookDown"):
            horizon = round(agent["cameraHorizon"]) + (15 if name == "LookDown" else -15)
            if not -30 <= horizon <= 60:
                return False, f"horizon {horizon} outside [-30, 60]"
            cmd = {"action": "TeleportFull", "x": agent["position"]["x"], "y": agent["position"]["y"],
                       "z": agent["position"]["z"], "rotation": agent["rotation"]["y"], "horizon": horizon,
                       "rotateOnTeleport": True}
        elif name in NAV_ACTIONS:
            cmd = dict(action=name, forceAction=True, **({"moveMagnitude": 0.25} if name == "MoveAhead" else {}))
        elif name == "PutObject":
            held = self._held()
            if held is None:
                return False, "nothing in hand to put"
            cmd = {"action": "PutObject", "objectId": held, "receptacleObjectId": target, "forceAction": True,
                       "placeStationary": True}
        elif name == "SliceObject":
            held = self._held()
            if held is None or "Knife" not in self._objects()[held]["objectType"]:
                return False, "SliceObject needs a Knife or ButterKnife in hand"
            cmd = {"action": name, "objectId": target}
        else:
            cmd = {"action": name, "objectId": target}
        self._event = self._controller.step(cmd)
        meta = self._event.metadata
        if meta["lastActionSuccess"]:
            self._update_states(name, target)
        return bool(meta["lastActionSuccess"]), str(meta.get("errorMessage") or "")

    def _update_states(self, name: str, target: str | None) -> None:
        """ALFRED's ThorEnv.update_states."""
        objs = self._objects()
        contents = lambda kind: {c for o in objs.values() if o["objectType"] == kind
                                 for c in (o.get("receptacleObjectIds") or [])}
        if name == "ToggleObjectOn" and target and "Microwave" in target:
            self.heated |= contents("Microwave")
        if name == "CloseObject" and target and "Fridge" in target:
            self.cooled |= contents("Fridge")
        if name == "ToggleObjectOn" and target and "Faucet" in target:
            faucet = objs[target]["position"]
            basins = [o for o in objs.values() if o["objectType"] == "SinkBasin"]
            if basins:
                near = min(basins, key=lambda b: sum((b["position"][k] - faucet[k]) ** 2 for k in "xyz"))
                self.cleaned |= set(near.get("receptacleObjectIds") or [])

    def _from_mask(self, mask: np.ndarray) -> str | None:
        ev = self._require()
        seg = np.asarray(ev.instance_segmentation_frame)
        held, objs = self._held(), self._objects()
        scores = []
        for colour, oid in ev.color_to_object_id.items():
            if oid not in objs or oid == held or not objs[oid].get("visible"):
                continue
            pixels = np.all(seg == np.array(colour, dtype=seg.dtype), axis=2)
            inter = np.logical_and(pixels, mask).sum()
            if inter:
                scores.append((inter / np.logical_or(pixels, mask).sum(), oid))
        return max(scores)[1] if scores else None

    # ---- reading ----------------------------------------------------------------------------
    def _pose(self) -> Pose:
        a = self._require().metadata["agent"]
        return Pose(x=a["position"]["x"], z=a["position"]["z"], rotation=a["rotation"]["y"] % 360,
                    horizon=a["cameraHorizon"], camera_height=a["position"]["y"] + AGENT_EYE_OFFSET)

    def _state(self, o: dict[str, Any]) -> ObjectState:
        p = o["position"]
        parents = o.get("parentReceptacles") or []
        return ObjectState(
            object_id=o["objectId"], object_type=o["objectType"], position=(p["x"], p["y"], p["z"]),
            parent_receptacle=parents[0] if parents else None,
            receptacle_object_ids=list(o.get("receptacleObjectIds") or []), visible=bool(o.get("visible")),
            distance=float(o.get("distance", 0.0)), pickupable=bool(o.get("pickupable")),
            receptacle=bool(o.get("receptacle")), openable=bool(o.get("openable")), is_open=bool(o.get("isOpen")),
            toggleable=bool(o.get("toggleable")), is_toggled=bool(o.get("isToggled")),
            sliceable=bool(o.get("sliceable")), is_sliced=bool(o.get("isSliced")),
            is_hot=o["objectId"] in self.heated, is_cold=o["objectId"] in self.cooled,
            is_clean=o["objectId"] in self.cleaned, is_dirty=bool(o.get("isDirty")),
            is_picked_up=bool(o.get("isPickedUp")))

    def _observe(self) -> Observation:
        ev = self._require()
        frames = None
        if self.render:
            seg_rgb = np.asarray(ev.instance_segmentation_frame)
            seg = np.zeros(seg_rgb.shape[:2], dtype=np.int32)
            ids: dict[str, str] = {}
            for n, (colour, oid) in enumerate(sorted(ev.color_to_object_id.items()), start=1):
                hit = np.all(seg_rgb == np.array(colour, dtype=seg_rgb.dtype), axis=2)
                if hit.any():
                    seg[hit], ids[str(n)] = n, oid
            frames = Frames(width=self.camera.width, height=self.camera.height, rgb=encode_rgb(np.asarray(ev.frame)),
                            depth=encode_depth(np.asarray(ev.depth_frame, dtype=np.float32)),
                            segmentation=encode_segmentation(seg), instance_ids=ids)
        visible = [self._state(o) for o in ev.metadata["objects"] if o.get("visible")]
        return Observation(episode_id=self._info.episode_id if self._info else "", step=self.steps, pose=self._pose(),
                           held_object=self._held(), visible_objects=visible, frames=frames)

    def world_view(self) -> World:
        """THOR's metadata as a World, for goals.py (same conditions as the builtin backend)."""
        plan = load_floor_plan(self._scene)
        pose = self._pose()
        world = World(plan, {}, Agent(pose.x, pose.z, int(pose.rotation), int(pose.horizon), pose.camera_height),
                      self._held(), set(self.heated), set(self.cooled), set(self.cleaned))
        for o in self._objects().values():
            p = o["position"]
            obj = new_object(o["objectType"], (p["x"], p["y"], p["z"]), fixed=not o.get("pickupable"),
                             object_id=o["objectId"])
            obj.is_toggled = bool(o.get("isToggled"))
            obj.children = list(o.get("receptacleObjectIds") or [])
            world.objects[obj.object_id] = obj
        for o in world.objects.values():
            for c in o.children:
                if c in world.objects:
                    world.objects[c].parent = o.object_id
        return world

    def goal_status(self) -> GoalStatus:
        visible = {o["objectId"] for o in self._require().metadata["objects"] if o.get("visible")}
        return goals.status(self.world_view(), self._goal, lambda o: o.object_id in visible)

    def state(self) -> StateResponse:
        self._require()
        return StateResponse(episode_id=self._info.episode_id, scene=self._scene, steps=self.steps,
                             failures=self.failures, terminated=self.terminated, truncated=self.truncated,
                             pose=self._pose(), held_object=self._held(),
                             objects=[self._state(o) for o in self._require().metadata["objects"]])

