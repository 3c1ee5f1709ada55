"""The built-in simulator: ALFRED scenes and rules in pure Python, rendered from boxes."""

from __future__ import annotations

import random
import uuid

from robogpt_shared.contracts.simulator import (
    INTERACT_ACTIONS,
    NAV_ACTIONS,
    Action,
    EpisodeNotStarted,
    GoalStatus,
    InvalidReset,
    Observation,
    ResetRequest,
    StateResponse,
    StepResult,
    UnknownObject,
)
from robogpt_shared.geometry import Camera

from robogpt_simulator import dynamics, goals
from robogpt_simulator.actions import check_action
from robogpt_simulator.appearance import FLAT, Appearance
from robogpt_simulator.backends.base import EpisodeInfo
from robogpt_simulator.backends.limits import EpisodeLimits, LimitCounters
from robogpt_shared.alfred import DEFAULT_DIR, find_trajectory
from robogpt_simulator.episode import Episode, episode_from_traj
from robogpt_simulator.masks import decode_mask, target_from_mask
from robogpt_simulator.observe import object_state, observation
from robogpt_simulator.visibility import visibility
from robogpt_simulator.world import SimObject, carry


class BuiltinSimulator(LimitCounters):
    name = "builtin"

    def __init__(self, *, trajectories_dir: str = str(DEFAULT_DIR), render: bool = True,
                 episode_id: str | None = None) -> None:
        self.trajectories_dir = trajectories_dir
        self.episode_id = episode_id
        self.default_render = render
        self._ep: Episode | None = None
        self._info: EpisodeInfo | None = None
        self.render = render
        self.camera = Camera()
        self.appearance = FLAT
        self.limits = EpisodeLimits()
        self.rng = random.Random(0)

    # ---- lifecycle --------------------------------------------------------------------------
    def reset(self, seed: int | None = None, options: ResetRequest | None = None) -> Observation:
        opts = options or ResetRequest()
        sources = [s for s in (opts.trajectory_id, opts.traj_data, opts.procedural) if s is not None]
        if len(sources) != 1:
            raise InvalidReset("reset needs exactly one of trajectory_id, traj_data, procedural")
        seed = seed if seed is not None else (opts.seed if opts.seed is not None else 0)
        if opts.trajectory_id is not None:
            row = find_trajectory(opts.trajectory_id, self.trajectories_dir)
            episode = episode_from_traj(row, source=opts.trajectory_id)
        elif opts.traj_data is not None:
            episode = episode_from_traj(opts.traj_data, source="upload")
        else:
            from robogpt_simulator.procedural import build_procedural

            episode = build_procedural(opts.procedural, seed)
        # commit only once the new episode is fully built: a bad reset leaves the old one intact
        self._ep = episode
        self.rng = random.Random(seed)
        self.render = opts.render
        self.camera = Camera(width=opts.frame_size, height=opts.frame_size)
        self.appearance = FLAT if opts.appearance_seed is None else Appearance.textured(opts.appearance_seed)
        self.limits = EpisodeLimits(max_steps=opts.max_steps, max_failures=opts.max_failures)
        episode_id = self.episode_id or uuid.UUID(int=random.Random(f"{seed}:{episode.source}").getrandbits(128)).hex
        self._info = EpisodeInfo(episode_id, episode.scene, episode.goal, episode.goal_text, episode.expert_path_length)
        return self._observe()

    def close(self) -> None:
        self._ep = None

    @property
    def info(self) -> EpisodeInfo | None:
        """The current episode's id, scene, goal and expert path length (None before a reset)."""
        return self._info

    @property
    def episode(self) -> Episode:
        return self._require()

    def _require(self) -> Episode:
        if self._ep is None:
            raise EpisodeNotStarted("no episode: call reset first")
        return self._ep

    # ---- stepping ---------------------------------------------------------------------------
    def step(self, action: Action) -> StepResult:
        ep = self._require()
        self.limits.check_open()
        target, recep, named = self._validate(action)
        world = ep.world
        if action.mask is not None:
            mask = decode_mask(action.mask, self.camera)  # 4xx before anything changes
            picked = target_from_mask(world, mask, self.camera)
            if picked is None:
                ok, msg = False, "Bad interact mask: no visible object under the mask"
            else:
                ok, msg = self._interact(action.action, picked, picked if action.action == "PutObject" else None, named)
        else:
            ok, msg = self._apply(action.action, target, recep, named)
        self.limits.record(ok, stop=action.action == "Stop")
        carry(world)
        return StepResult(observation=self._observe(), action_success=ok, error_message=msg,
                          terminated=self.terminated, truncated=self.truncated, steps=self.steps,
                          failures=self.failures, goal=self.goal_status())

    def _validate(self, action: Action) -> tuple[SimObject | None, SimObject | None, SimObject | None]:
        """Reject malformed actions before anything changes; resolve ids (unknown id: 4xx)."""
        check_action(action)
        name = action.action
        if name in NAV_ACTIONS or name == "Stop":
            return None, None, None
        world = self._require().world

        def resolve(oid: str | None) -> SimObject | None:
            if oid is None:
                return None
            obj = world.resolve(oid)
            if obj is None:
                raise UnknownObject(f"no object {oid!r} in this episode", detail={"object_id": oid})
            return obj

        if name == "PutObject":
            return None, resolve(action.receptacle_object_id), resolve(action.object_id)
        return resolve(action.object_id), None, None

    def _apply(self, name: str, target: SimObject | None, recep: SimObject | None,
               named: SimObject | None) -> tuple[bool, str]:
        world = self._require().world
        if name == "MoveAhead":
            return dynamics.move_ahead(world)
        if name in ("RotateLeft", "RotateRight"):
            return dynamics.rotate(world, -90 if name == "RotateLeft" else 90)
        if name in ("LookUp", "LookDown"):
            return dynamics.look(world, -dynamics.HORIZON_STEP if name == "LookUp" else dynamics.HORIZON_STEP)
        if name == "Stop":
            return True, ""
        return self._interact(name, target, recep, named)

    def _interact(self, name: str, target: SimObject | None, recep: SimObject | None,
                  named: SimObject | None) -> tuple[bool, str]:
        world = self._require().world
        assert name in INTERACT_ACTIONS
        if name == "PickupObject":
            return dynamics.pickup(world, target)
        if name == "PutObject":
            return dynamics.put(world, recep, named)
        if name in ("OpenObject", "CloseObject"):
            return dynamics.set_open(world, target, name == "OpenObject")
        if name in ("ToggleObjectOn", "ToggleObjectOff"):
            return dynamics.set_toggle(world, target, name == "ToggleObjectOn")
        return dynamics.slice_object(world, target)

    # ---- reading ----------------------------------------------------------------------------
    def _observe(self) -> Observation:
        ep = self._require()
        return observation(self._info.episode_id, self.steps, ep.world, render=self.render, camera=self.camera,
                           appearance=self.appearance)

    def goal_status(self) -> GoalStatus:
        ep = self._require()
        vis = visibility(ep.world, self.camera)
        return goals.status(ep.world, ep.goal, lambda o: vis.get(o.object_id, (False, 0.0))[0])

    def state(self) -> StateResponse:
        ep = self._require()
        vis = visibility(ep.world, self.camera)
        objs = [object_state(ep.world, o, vis) for o in ep.world.live()]
        return StateResponse(episode_id=self._info.episode_id, scene=ep.scene, steps=self.steps,
                             failures=self.failures, terminated=self.terminated, truncated=self.truncated,
                             pose=ep.world.agent.pose(), held_object=ep.world.held, objects=objs)

