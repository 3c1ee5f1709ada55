"""The agent's body: acting in the simulator, feeding every frame to perception, remembering sightings.

Every low-level action goes through `act`: one simulator step, one frame posted to the perception
map, the sightings (object type, id, world centroid) that frame produced, and a step record. The
simulator owns ALFRED's limits: a step it answers `truncated` (or `terminated`) ends the episode
(`Truncated`).
"""

from __future__ import annotations

import math
from collections.abc import Awaitable, Callable
from dataclasses import dataclass, field

import numpy as np

from robogpt_shared.clients.perception import frame_request
from robogpt_shared.contracts.episode import StepRecord
from robogpt_shared.contracts.perception import FrameResponse
from robogpt_shared.contracts.simulator import Action, GoalStatus, ObjectState, Observation, StepResult
from robogpt_shared.ports import PerceptionPort, SimulatorPort

from robogpt_orchestrator.agent.held import without_held
from robogpt_orchestrator.agent.navigation import MapView, Navigator


class Truncated(Exception):
    """ALFRED's limits were reached: the episode ends where it is."""


@dataclass
class Sighting:
    object_type: str
    object_id: str | None
    xyz: tuple[float, float, float]
    step: int


@dataclass
class Body:
    simulator: SimulatorPort
    perception: PerceptionPort
    sim_episode: str
    map_id: str
    observation: Observation
    simulator_sightings: bool = True  # gt setting: the simulator's visible objects count as sightings
    on_step: Callable[[StepRecord], Awaitable[None]] | None = None
    plan_step: int | None = None
    steps: int = 0
    failures: int = 0
    goal: GoalStatus | None = None
    confirmed: list[str] = field(default_factory=list)
    inventory: list[str] = field(default_factory=list)
    sightings: dict[str, Sighting] = field(default_factory=dict)
    nav: Navigator = field(default_factory=Navigator)
    last: StepResult | None = None

    # ---- perception ---------------------------------------------------------------------------
    async def perceive(self) -> FrameResponse:
        request = without_held(frame_request(self.observation), self.observation)
        frame = await self.perception.post_frame(self.map_id, request)
        self.inventory, self.confirmed = list(frame.inventory), list(frame.confirmed)
        for o in frame.objects:
            if o.centroid is None or o.object_type == "Floor":
                continue
            key = o.object_id or f"{o.object_type}@{round(o.centroid[0], 1)},{round(o.centroid[2], 1)}"
            self.sightings[key] = Sighting(o.object_type, o.object_id, tuple(o.centroid), self.steps)
        if self.simulator_sightings:
            for v in self.observation.visible_objects:
                if v.visible and v.object_id != self.observation.held_object:
                    self.sightings[v.object_id] = Sighting(v.object_type, v.object_id, tuple(v.position), self.steps)
        held = self.observation.held_object
        if held is not None:
            self.sightings.pop(held, None)
        return frame

    async def map_view(self) -> MapView:
        view = MapView.from_response(await self.perception.get_map(self.map_id))
        self.nav.update(view, self.observation.pose)
        return view

    # ---- acting -------------------------------------------------------------------------------
    async def act(self, name: str, *, object_id: str | None = None, receptacle: str | None = None) -> bool:
        action = Action(action=name, object_id=object_id, receptacle_object_id=receptacle)
        if name == "MoveAhead":
            ahead = self.ahead()
        result: StepResult = await self.simulator.step(self.sim_episode, action)
        self.last, self.observation, self.goal = result, result.observation, result.goal
        self.steps, self.failures = result.steps, result.failures
        if name == "MoveAhead":
            if result.action_success:
                self.nav.traversed.add(ahead)
            else:
                self.nav.bumped.add(ahead)
        if self.on_step is not None:
            await self.on_step(StepRecord(index=self.steps - 1, action=name, object_id=object_id or receptacle,
                                          success=result.action_success,
                                          error_message=result.error_message or None, plan_step=self.plan_step,
                                          pose=result.observation.pose))
        await self.perceive()
        if result.truncated or result.terminated:
            raise Truncated(result.error_message or "the simulator ended the episode")
        return result.action_success

    def ahead(self) -> tuple[int, int]:
        from robogpt_orchestrator.agent.navigation import HEADINGS, heading_of, lattice_of

        i, j = lattice_of(self.observation.pose)
        di, dj = HEADINGS[heading_of(self.observation.pose.rotation)]
        return i + di, j + dj

    async def look_to(self, horizon: int) -> None:
        while self.observation.pose.horizon > horizon + 1e-6:
            if not await self.act("LookUp"):
                return
        while self.observation.pose.horizon < horizon - 1e-6:
            if not await self.act("LookDown"):
                return

    # ---- what is where --------------------------------------------------------------------------
    def visible(self, object_type: str) -> list[ObjectState]:
        """Visible objects of a type, nearest first (the simulator's `visible`: in view, within 1.5 m)."""
        found = [o for o in self.observation.visible_objects if o.object_type == object_type and o.visible]
        return sorted(found, key=lambda o: o.distance)

    def known(self, object_type: str, exclude: set[str] = frozenset()) -> list[Sighting]:
        """Sighted instances of a type, nearest to the agent first."""
        p = self.observation.pose
        items = [s for k, s in self.sightings.items() if s.object_type == object_type and k not in exclude]
        return sorted(items, key=lambda s: math.hypot(s.xyz[0] - p.x, s.xyz[2] - p.z))

    def forget(self, sighting: Sighting) -> None:
        for k, s in list(self.sightings.items()):
            if s is sighting:
                del self.sightings[k]

    def target_points(self, view: MapView, sighting: Sighting) -> np.ndarray:
        """The map cells of the sighted object's blob (its type's cells within 0.7 m of the centroid);
        the centroid alone when the type has no channel."""
        pts = view.points(sighting.object_type)
        centre = np.array([sighting.xyz[0], sighting.xyz[2]])
        if len(pts):
            near = pts[np.hypot(*(pts - centre).T) <= 0.7]
            if len(near):
                return near
        return centre[None]
