"""RoboSkill on the semantic map: Navigate (to a known instance, else search) and the interactions.

Navigate X: the nearest sighted instance of X (not one the agent already placed) is reached by
planning on the map's obstacle channel to a state that sees its map cells, then the camera is
tilted at it; it counts as reached when the simulator reports an X visible. Unknown X: search the
receptacles where X usually lies (priors learned from ALFRED train), opening closed containers,
then explore frontiers (free lattice points next to unexplored map), spinning at each.

A basin is a sink where a faucet runs into it: of several sighted basins, one with a faucet sighted
beside it comes first (ALFRED's clean rule washes what the basin nearest the faucet holds, and some
houses have a bathtub basin that is typed SinkBasin).

Interactions act on the visible instance by id: the one Navigate reached when its type matches,
else the nearest. `Put X` puts the held object into the receptacle Navigate reached, or the nearest
visible receptacle that accepts it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from robogpt_shared.contracts.plan import Action as PlanAction
from robogpt_shared.contracts.plan import PlanStep
from robogpt_shared.contracts.simulator import ObjectState
from robogpt_shared.ontology import load_ontology

from robogpt_orchestrator.agent.body import Body, Sighting
from robogpt_orchestrator.agent.navigation import horizon_for, lattice_of
from robogpt_orchestrator.agent.priors import receptacle_order

REPLAN_EVERY = 6  # moves between refreshes of the map while walking
WALK_HORIZON = 30  # the camera's tilt while walking: maps the floor and furniture ahead (ALFRED starts at 30)
MAX_BUMPS = 4  # failed moves before a walk to one target gives up
MAX_WALK = 120  # actions one walk to one target may take
FED_BY = {"SinkBasin": "Faucet", "BathtubBasin": "Faucet"}  # a basin's water comes from its faucet
FIXTURE_REACH = 1.0  # metres (floor distance) within which a faucet serves a basin
SIMULATOR_ACTION = {
    PlanAction.OPEN: "OpenObject", PlanAction.CLOSE: "CloseObject", PlanAction.TOGGLE_ON: "ToggleObjectOn",
    PlanAction.TOGGLE_OFF: "ToggleObjectOff", PlanAction.SLICE: "SliceObject",
}


@dataclass
class SearchBudget:
    receptacle_visits: int = 12
    per_type: int = 3
    frontier_visits: int = 10


@dataclass
class Skills:
    body: Body
    budget: SearchBudget = field(default_factory=SearchBudget)
    focus: str | None = None  # object id Navigate reached
    placed: set[str] = field(default_factory=set)
    last_put: str | None = None
    last_put_type: str | None = None
    put_into: dict[str, str] = field(default_factory=dict)  # receptacle type -> the instance last put into
    looked: set[tuple[int, int]] = field(default_factory=set)  # lattice points the agent looked around at

    # ---- navigation -----------------------------------------------------------------------------
    async def go_to(self, sighting: Sighting) -> bool:
        """Walk to a state that sees the sighting's cells, tilt at it; True if its type is then visible."""
        b = self.body
        bumps, start, tilted = 0, b.steps, False
        while True:
            view = await b.map_view()
            points = b.target_points(view, sighting)
            path = self._path(view, points)
            feeling = path is None  # boxed in on the map: feel the way out, then plan again
            if feeling:
                path = b.nav.feel_out(b.observation.pose)
                if path is None:
                    return False
            if "MoveAhead" in path and b.observation.pose.horizon != WALK_HORIZON and not tilted:
                tilted = True  # once per walk: see the way ahead, not the floor at the feet
                await b.look_to(WALK_HORIZON)
                continue
            arrived = True
            for n, a in enumerate(path):
                if not await b.act(a):
                    bumps += 1
                    arrived = False
                    break
                if a == "MoveAhead" and n >= REPLAN_EVERY and n % REPLAN_EVERY == 0 and len(path) - n > 2:
                    arrived = False  # refresh the map and re-plan from here (not a failure)
                    break
            if arrived and not feeling:
                break
            if bumps >= MAX_BUMPS or b.steps - start >= MAX_WALK:
                return False
        want = horizon_for(b.observation.pose, sighting.xyz)
        await b.look_to(want)
        for h in (want, want + 15, want - 15, want + 30, want - 30):
            if -30 <= h <= 60:
                await b.look_to(h)
                if b.visible(sighting.object_type):
                    return True
        return False

    def _path(self, view, points) -> list[str] | None:
        """Close viewpoints first (what comes next is usually near), then farther, then a wider view;
        when nothing is reachable, once more with the clearances cut (a cell from obstacles, 0.25 m
        from the walls); the next map refresh restores them."""
        nav, pose = self.body.nav, self.body.observation.pose
        for relaxed in (False, True):
            if relaxed:  # a cell of clearance, a thinner wall margin
                saved = nav.clearance, nav.wall_margin
                nav.clearance, nav.wall_margin = 0.05, 0.25
                nav.update(view, pose)
                nav.clearance, nav.wall_margin = saved
            for reach, slack in ((0.9, 0.0), (None, 0.0), (None, 0.25)):
                path = nav.plan(pose, nav.sees(points, reach=reach, slack=slack))
                if path is not None:
                    return path
        return None

    async def navigate(self, object_type: str) -> bool:
        b = self.body
        exclude = self.placed if pickupable(object_type) else set()
        tried: set[int] = set()
        for _ in range(3):
            cands = [s for s in b.known(object_type, exclude) if id(s) not in tried]
            used = self.put_into.get(object_type)  # a second object goes where the first went (pick two)
            cands.sort(key=lambda s: (s.object_id != used, not self._fed(s)))
            if not cands:
                break
            s = cands[0]
            tried.add(id(s))
            if await self.go_to(s):
                self._focus(object_type, s)
                return True
            if not b.visible(object_type) and (s.object_id is None or pickupable(object_type)):
                b.forget(s)  # a movable thing may have moved; furniture seen by id stays where it is
        return False

    def _fed(self, s: Sighting) -> bool:
        """Whether the fixture that feeds this kind of receptacle (a basin's faucet) is sighted beside it;
        True for a kind that needs none."""
        fixture = FED_BY.get(s.object_type)
        return fixture is None or any(math.hypot(f.xyz[0] - s.xyz[0], f.xyz[2] - s.xyz[2]) <= FIXTURE_REACH
                                      for f in self.body.known(fixture))

    def _focus(self, object_type: str, s: Sighting) -> None:
        vis = [o for o in self.body.visible(object_type) if o.object_id not in self.placed] or self.body.visible(object_type)
        ids = [o.object_id for o in vis]
        self.focus = s.object_id if s.object_id in ids else (ids[0] if ids else None)

    async def find(self, object_type: str) -> bool:
        """Navigate to an instance, searching for one first when none has been seen."""
        if await self.navigate(object_type):
            return True
        return await self.search(object_type) and await self.navigate(object_type)

    async def search(self, object_type: str) -> bool:
        b = self.body
        exclude = set(self.placed)
        seen_ids: set[str] = set()
        visits = 0
        info = load_ontology().objects.get(object_type)
        order = receptacle_order(object_type) if info is None or info.pickupable else []  # furniture: explore
        for recep in order:
            for s in b.known(recep)[:self.budget.per_type]:  # a row of six drawers must not eat the budget
                if visits >= self.budget.receptacle_visits:
                    break
                if s.object_id in seen_ids:
                    continue
                seen_ids.add(s.object_id or str(id(s)))
                visits += 1
                if await self.go_to(s):
                    await self._peek(recep, object_type, s.object_id)
                if b.known(object_type, exclude):
                    return True
        if await self._look_around(object_type, exclude):
            return True
        for _ in range(self.budget.frontier_visits):
            view = await b.map_view()
            goal = b.nav.frontier_goal(view, b.observation.pose, self.looked) or \
                b.nav.coverage_goal(self.looked)
            path = b.nav.plan(b.observation.pose, goal) if goal else None
            if not path:  # boxed in on the map: feel the way out, then look for frontiers again
                path = b.nav.feel_out(b.observation.pose)
                if path is None:
                    break
                for a in path:
                    await b.act(a)
                continue
            await b.look_to(WALK_HORIZON)
            for a in path:
                if not await b.act(a):
                    break
            if await self._look_around(object_type, exclude):
                return True
        return bool(b.known(object_type, exclude))

    async def _look_around(self, object_type: str, exclude: set[str]) -> bool:
        """Spin once at eye level and once looking down, stopping when the object is sighted."""
        b = self.body
        self.looked.add(lattice_of(b.observation.pose))
        for horizon in (0, 45):
            await b.look_to(horizon)
            for _ in range(4):
                await b.act("RotateRight")
                if b.known(object_type, exclude):
                    return True
        return False

    async def _peek(self, recep: str, object_type: str, object_id: str | None = None) -> bool:
        """Open the closed container walked to (else the nearest in view) to look inside; close it again
        if the object is not there."""
        b = self.body
        for o in sorted(b.visible(recep), key=lambda o: o.object_id != object_id):
            if o.openable and not o.is_open:
                if await b.act("OpenObject", object_id=o.object_id):
                    if b.known(object_type, self.placed):
                        return True
                    # a fridge's shelves span the view: tilt through them
                    if await self._tilt_until(lambda: bool(b.known(object_type, self.placed)), (30, 0, 60)):
                        return True
                    await b.act("CloseObject", object_id=o.object_id)
                break
        return bool(b.known(object_type, self.placed))

    # ---- interactions ---------------------------------------------------------------------------
    def _pick(self, object_type: str) -> ObjectState | None:
        """The instance to act on: the one Navigate reached, else the one last put down (heat, cool and
        clean put it somewhere and take it back), else the nearest not already placed."""
        vis = self.body.visible(object_type)
        for wanted in (self.focus, self.last_put):
            for o in vis:
                if o.object_id == wanted:
                    return o
        fresh = [o for o in vis if o.object_id not in self.placed]
        return (fresh or vis or [None])[0]

    def _receptacle(self, refused: set[str]) -> ObjectState | None:
        """Where `Put` goes: the receptacle Navigate reached, else the nearest visible one that is open
        (or cannot close) and accepts the held object."""
        b = self.body
        held = b.observation.held_object
        held_type = held.split("|")[0] if held else None
        onto = load_ontology()
        for o in b.observation.visible_objects:
            if o.object_id == self.focus and o.receptacle and o.object_id not in refused:
                return o
        recs = [o for o in b.observation.visible_objects if o.receptacle and o.visible and o.object_id != held
                and o.object_id not in refused and (o.is_open or not o.openable)]
        fitting = [o for o in recs if held_type and onto.accepts(o.object_type, held_type)]
        return min(fitting or recs, key=lambda o: o.distance, default=None)

    async def interact(self, step: PlanStep) -> bool:
        b = self.body
        refused: set[str] = set()
        for attempt in range(2):
            if step.action is PlanAction.PUT:
                target = self._receptacle(refused)
            else:
                target = self._pick(step.object)
            if target is None:
                if attempt == 0 and step.action is not PlanAction.PUT and \
                        (await self._back_to_last_put(step.object) or await self.find(step.object)):
                    continue
                return False
            if step.action is PlanAction.PICKUP:
                if b.observation.held_object == target.object_id:
                    return True
                ok = await b.act("PickupObject", object_id=target.object_id)
            elif step.action is PlanAction.PUT:
                held = b.observation.held_object
                if held is None:
                    return False
                ok = await b.act("PutObject", receptacle=target.object_id)
                if not ok:
                    refused.add(target.object_id)
                else:
                    self.put_into[target.object_type] = target.object_id
                    self.placed.add(held)
                    self.last_put, self.last_put_type = held, step.object
            else:
                if self._already(step.action, target):
                    return True
                ok = await b.act(SIMULATOR_ACTION[step.action], object_id=target.object_id)
            if ok:
                return True
        return False

    async def _back_to_last_put(self, object_type: str) -> bool:
        """Heat, cool and clean put the object somewhere and take it back: look at where it was put
        (it is out of view, e.g. at the edge of an opened fridge) instead of searching for another one."""
        if self.last_put is None or self.last_put_type != object_type:
            return False
        b = self.body
        s = b.sightings.get(self.last_put) or next(
            (x for x in b.sightings.values() if self.focus is not None and x.object_id == self.focus), None)
        if s is None:
            return False
        await self.go_to(Sighting(object_type, self.last_put, s.xyz, s.step))
        def in_view() -> bool:
            return any(o.object_id == self.last_put for o in b.visible(object_type))

        for turn in range(4):  # it may lie at the receptacle's far end: tilt through the view, then turn
            if await self._tilt_until(in_view, (b.observation.pose.horizon, 30, 0, 45, 60)):
                self.focus = self.last_put
                return True
            if turn < 3:
                await b.act("RotateRight")
        return False

    async def _tilt_until(self, found, horizons: tuple[int, ...]) -> bool:
        """Look at each horizon in turn until `found()` holds."""
        for h in horizons:
            await self.body.look_to(h)
            if found():
                return True
        return False

    @staticmethod
    def _already(action: PlanAction, o: ObjectState) -> bool:
        return {PlanAction.OPEN: o.is_open, PlanAction.CLOSE: not o.is_open,
                PlanAction.TOGGLE_ON: o.is_toggled, PlanAction.TOGGLE_OFF: not o.is_toggled}.get(action, False)


def pickupable(object_type: str) -> bool:
    info = load_ontology().objects.get(object_type)
    return bool(info and info.pickupable)
