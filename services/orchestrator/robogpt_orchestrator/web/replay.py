"""Frames of any step of an episode, by replaying it: no frame is ever stored.

The simulator is deterministic, so step k of an episode is its task's reset followed by its first k
recorded actions. A `ReplayCache` keeps one replay session (a simulator episode of its own) per
episode in an LRU: asking for step k steps the session forward from where it stands, or resets it
and steps from 0 when k lies behind it and is not among the last frames it kept. Each replayed step
is checked against the record: the same action outcome and the same pose (`diverged_at` names the
first step that differs). Objects visible in each replayed frame become the *known objects* of the
map view (first step seen, and where they were at each later sighting).
"""

from __future__ import annotations

import asyncio
import base64
import zlib
from collections import OrderedDict
from collections.abc import Awaitable, Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from robogpt_shared.contracts.episode import EpisodeOptions, StepRecord, TaskSpec
from robogpt_shared.contracts.simulator import Action, Observation, ResetRequest, StepResult
from robogpt_shared.contracts.viewer import FrameNotReady, KnownObject
from robogpt_shared.geometry import Pose, decode_depth, decode_segmentation
from robogpt_shared.kit.errors import NotFound, ServiceError

VIEWS = ("rgb", "depth", "segmentation")
MAX_DEPTH_M = 10.0
POSE_TOLERANCE = 1e-4


class ReplaySource(Protocol):
    """An episode to replay: its task, its seed and its recorded actions (they may still grow)."""

    key: str  # changes when the recorded actions are rewritten (a new attempt)
    task: TaskSpec
    seed: int
    data_dirs: list[Path]

    async def count(self) -> int: ...

    async def records(self, start: int, stop: int) -> list[StepRecord]:
        """Records start..stop-1."""


@dataclass
class Sighting:
    object_type: str
    first_seen: int
    moves: list[tuple[int, float, float]]  # (step, x, z) whenever it was seen somewhere new

    def at(self, k: int) -> tuple[float, float]:
        x, z = self.moves[0][1:]
        for step, mx, mz in self.moves:
            if step > k:
                break
            x, z = mx, mz
        return x, z


@dataclass
class Frame:
    """One replayed step, kept compact: the PNGs (depth already coloured), pose and what was visible."""

    step: int
    pose: Pose
    held_object: str | None
    visible: list[str]
    record: StepRecord | None
    rgb: bytes
    depth: bytes
    segmentation: str  # the simulator's 16-bit PNG (base64), coloured when asked for
    instance_ids: dict[str, str]
    size: tuple[int, int]

    @classmethod
    def of(cls, step: int, observation: Observation, record: StepRecord | None) -> Frame:
        frames = observation.frames
        if frames is None:
            raise FrameNotReady("the simulator returned no frames for this step")
        return cls(step, observation.pose, observation.held_object,
                   [o.object_id for o in observation.visible_objects if o.visible], record,
                   base64.b64decode(frames.rgb), depth_png(decode_depth(frames.depth, (frames.height, frames.width))),
                   frames.segmentation, dict(frames.instance_ids), (frames.height, frames.width))

    def png(self, view: str) -> bytes:
        if view == "rgb":
            return self.rgb
        if view == "depth":
            return self.depth
        if view == "segmentation":
            return segmentation_png(decode_segmentation(self.segmentation, self.size), self.instance_ids)
        raise NotFound(f"no view {view!r}", detail={"views": list(VIEWS)})


@dataclass
class Session:
    sim_episode: str | None = None
    at: int = -1  # actions applied; -1 before the reset
    kept: OrderedDict[int, Frame] = field(default_factory=OrderedDict)
    sightings: dict[str, Sighting] = field(default_factory=dict)
    diverged_at: int | None = None
    lock: asyncio.Lock = field(default_factory=asyncio.Lock)

    def known(self, k: int) -> list[KnownObject]:
        out = []
        for oid, s in self.sightings.items():
            if s.first_seen <= k:
                x, z = s.at(k)
                out.append(KnownObject(object_id=oid, object_type=s.object_type, x=x, z=z, first_seen=s.first_seen))
        return sorted(out, key=lambda o: (o.first_seen, o.object_id))


def action_of(record: StepRecord) -> Action:
    """The simulator action a step record names (PutObject records its receptacle as the object)."""
    if record.action == "PutObject":
        return Action(action="PutObject", receptacle_object_id=record.object_id)
    return Action(action=record.action, object_id=record.object_id)


def same_pose(a, b) -> bool:
    return all(abs(getattr(a, f) - getattr(b, f)) <= POSE_TOLERANCE for f in ("x", "z", "rotation", "horizon"))


def diverges(result: StepResult, record: StepRecord) -> bool:
    """Whether a replayed step differs from its record: its success, or its pose past POSE_TOLERANCE."""
    return result.action_success != record.success or (
        record.pose is not None and not same_pose(result.observation.pose, record.pose))


def replay_reset(source: ReplaySource) -> ResetRequest:
    """The reset a replay of `source` starts from: its task, its seed, frames rendered."""
    from robogpt_orchestrator.tasks import resolve_task

    task = resolve_task(source.task, source.data_dirs, EpisodeOptions(seed=source.seed))
    return task.reset.model_copy(update={"render": True})


class ReplayCache:
    def __init__(self, simulator_for: Callable[[], Awaitable[Any]] | Any, *, owns_simulator: bool = False,
                 max_sessions: int = 8, kept_frames: int = 1000) -> None:
        """`owns_simulator`: the simulator client `simulator_for` makes is this cache's, closed with it."""
        self._simulator_for = simulator_for
        self.owns_simulator = owns_simulator
        self._simulator = None
        self.max_sessions = max_sessions
        self.kept_frames = kept_frames
        self.sessions: OrderedDict[str, Session] = OrderedDict()
        self.steps_replayed = 0  # every simulator step taken for replays (a cost figure for tests and docs)

    async def simulator(self):
        if self._simulator is None:
            made = self._simulator_for() if callable(self._simulator_for) else self._simulator_for
            self._simulator = await made if asyncio.iscoroutine(made) else made
        return self._simulator

    def _session(self, key: str) -> Session:
        session = self.sessions.get(key)
        if session is None:
            session = self.sessions[key] = Session()
        self.sessions.move_to_end(key)
        while len(self.sessions) > self.max_sessions:
            _, old = self.sessions.popitem(last=False)
            asyncio.get_running_loop().create_task(self._close(old))
        return session

    async def _close(self, session: Session) -> None:
        if session.sim_episode is None:
            return
        episode, session.sim_episode = session.sim_episode, None
        try:
            await (await self.simulator()).close_episode(episode)
        except ServiceError:
            pass  # gone already (the simulator keeps a bounded number of episodes)

    async def aclose(self) -> None:
        for session in list(self.sessions.values()):
            await self._close(session)
        self.sessions.clear()
        if self.owns_simulator and self._simulator is not None:
            simulator, self._simulator = self._simulator, None
            await simulator.aclose()

    async def frame(self, source: ReplaySource, k: int) -> tuple[Frame, Session]:
        """Step k of `source` (0: after the reset; n: after the n-th recorded action)."""
        n = await source.count()
        if n == 0 or k > n:
            raise FrameNotReady(f"step {k} is not recorded yet ({n} actions so far)",
                                detail={"step": k, "steps_available": n})
        session = self._session(source.key)
        async with session.lock:
            kept = session.kept.get(k)
            if kept is not None:
                session.kept.move_to_end(k)
                return kept, session
            try:
                await self._advance(source, session, k)
            except NotFound:  # the simulator dropped our episode (its LRU): start again once
                session.sim_episode, session.at = None, -1
                await self._advance(source, session, k)
            return session.kept[k], session

    def _keep(self, session: Session, frame: Frame) -> None:
        session.kept[frame.step] = frame
        while len(session.kept) > self.kept_frames:
            session.kept.popitem(last=False)

    def _see(self, session: Session, step: int, observation: Observation) -> None:
        for o in observation.visible_objects:
            if not o.visible:
                continue
            x, z = round(o.position[0], 3), round(o.position[2], 3)
            s = session.sightings.get(o.object_id)
            if s is None:
                session.sightings[o.object_id] = Sighting(o.object_type, step, [(step, x, z)])
            elif s.moves[-1][1:] != (x, z) and step > s.moves[-1][0]:
                s.moves.append((step, x, z))

    async def _reset(self, source: ReplaySource, session: Session) -> None:
        sim = await self.simulator()
        if session.sim_episode is not None:
            await self._close(session)
        reset = await sim.reset(replay_reset(source))
        session.sim_episode, session.at = reset.episode_id, 0
        session.kept.clear()
        session.sightings.clear()
        session.diverged_at = None
        self._see(session, 0, reset.observation)
        self._keep(session, Frame.of(0, reset.observation, None))

    async def _advance(self, source: ReplaySource, session: Session, k: int) -> None:
        if session.sim_episode is None or session.at < 0 or k < session.at:
            await self._reset(source, session)
        if k == session.at:
            return  # kept by the reset
        sim = await self.simulator()
        records = await source.records(session.at, k)
        for record in records:
            result = await sim.step(session.sim_episode, action_of(record))
            self.steps_replayed += 1
            session.at += 1
            if diverges(result, record) and session.diverged_at is None:
                session.diverged_at = session.at
            self._see(session, session.at, result.observation)
            self._keep(session, Frame.of(session.at, result.observation, record))
        if session.at != k:  # the records shrank under us (a restarted attempt): report, do not guess
            raise FrameNotReady(f"step {k} is not recorded", detail={"step": k, "steps_available": session.at})


# ---- images -------------------------------------------------------------------------------------------
def _png(image: np.ndarray) -> bytes:
    import cv2

    ok, buf = cv2.imencode(".png", image)
    if not ok:
        raise ValueError("PNG encoding failed")
    return buf.tobytes()


def _colour_of(name: str) -> tuple[int, int, int]:
    h = zlib.crc32(name.encode())
    return 60 + (h & 0xFF) % 180, 60 + (h >> 8 & 0xFF) % 180, 60 + (h >> 16 & 0xFF) % 180


def depth_png(depth: np.ndarray) -> bytes:
    """Depth as a colour map scaled to the frame's far end (near = bright, black = no reading)."""
    import cv2

    far = float(np.percentile(depth[depth > 0], 98)) if (depth > 0).any() else 1.0
    far = min(max(far, 0.5), MAX_DEPTH_M)
    scaled = (255 * (1 - np.clip(depth, 0, far) / far)).astype(np.uint8)
    image = cv2.applyColorMap(scaled, cv2.COLORMAP_VIRIDIS)
    image[depth <= 0] = 0
    return _png(image)


def segmentation_png(ids: np.ndarray, instance_ids: dict[str, str]) -> bytes:
    """One colour per object instance (the same object keeps its colour in every frame)."""
    lut = np.zeros((int(ids.max(initial=0)) + 1, 3), np.uint8)
    for sid, oid in instance_ids.items():
        if sid.isdigit() and int(sid) < len(lut):
            lut[int(sid)] = _colour_of(oid)[::-1]  # BGR for OpenCV
    return _png(lut[ids])
