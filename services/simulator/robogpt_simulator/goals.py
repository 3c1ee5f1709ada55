"""Goal conditions: ALFRED's seven task types (env/tasks.py goal_conditions_met) and the new kinds.

ALFRED matches targets by substring of the objectId (`get_objects_with_name_and_prop`: "Apple"
matches "Apple|..|AppleSliced_2"), reads direct `receptacleObjectIds`, and takes heat / cool / clean
from ThorEnv's sets. `check(world, goal, visible)` returns (satisfied, total); success is
satisfied == total. The goal lives here, not in the simulator's dynamics.
"""

from __future__ import annotations

from collections.abc import Callable

from robogpt_shared.contracts.simulator import GoalSpec, GoalStatus

from robogpt_simulator.world import SimObject, World

Visible = Callable[[SimObject], bool]


def _named(world: World, name: str | None, prop: str) -> list[SimObject]:
    if not name:
        return []
    return [o for o in world.live() if name in o.object_id and getattr(o, prop)]


def _in(obj: SimObject, recep: SimObject) -> bool:
    return obj.parent == recep.object_id


def _alfred(world: World, g: GoalSpec, visible: Visible) -> tuple[int, int]:
    obj_name = (g.object_type or "") + ("Sliced" if g.sliced else "")
    s, ts = 0, 0
    pickups = _named(world, obj_name, "pickupable")
    if g.sliced:
        ts += 1
        s += any("Sliced" in p.object_id for p in pickups)
    tt = g.task_type
    if tt == "look_at_obj_in_light":
        ts += 2
        lamps = _named(world, g.toggle_type, "toggleable")
        s += any(t.is_toggled and visible(t) for t in lamps)
        s += any(p.object_id == world.held for p in pickups)
        return s, ts
    receps = _named(world, g.parent_type, "receptacle")
    if tt == "pick_two_obj_and_place":
        ts += 2
        best = max((sum(_in(p, r) for p in pickups) for r in receps), default=0)
        return s + min(best, 2), ts
    if tt == "pick_and_place_with_movable_recep":
        ts += 3
        movables = _named(world, g.mrecep_type, "pickupable")
        s += any(_in(p, m) for p in pickups for m in movables)
        s += any(_in(m, r) for m in movables for r in receps)
        s += any(_in(p, m) and _in(m, r) for p in pickups for m in movables for r in receps)
        return s, ts
    in_place = [p for p in pickups if any(_in(p, r) for r in receps)]
    if tt == "pick_and_place_simple":
        return s + (1 if in_place else 0), ts + 1
    state = {"pick_heat_then_place_in_recep": world.heated, "pick_cool_then_place_in_recep": world.cooled,
             "pick_clean_then_place_in_recep": world.cleaned}[tt]
    changed = [p for p in pickups if p.object_id in state]
    ts += 3
    s += bool(in_place) + bool(changed) + any(p.object_id in state for p in in_place)
    return s, ts


def _n_in_receptacle(world: World, g: GoalSpec) -> tuple[int, int]:
    receps = [o for o in world.live() if o.object_type == g.parent_type]
    objs = [o for o in world.live() if o.object_type == g.object_type]
    best = max((sum(_in(o, r) for o in objs) for r in receps), default=0)
    return min(best, g.count), g.count


def _fetch(world: World, g: GoalSpec) -> tuple[int, int]:
    held = world.objects[world.held] if world.held else None
    return (1 if held is not None and held.object_type == g.object_type else 0), 1


def check(world: World, goal: GoalSpec, visible: Visible) -> tuple[int, int]:
    if goal.kind == "alfred":
        return _alfred(world, goal, visible)
    if goal.kind == "n_in_receptacle":
        return _n_in_receptacle(world, goal)
    if goal.kind == "fetch_from_container":
        return _fetch(world, goal)
    s = ts = 0
    for part in goal.parts:
        ps, pts = check(world, part, visible)
        s, ts = s + ps, ts + pts
    return s, ts


def status(world: World, goal: GoalSpec, visible: Visible) -> GoalStatus:
    s, ts = check(world, goal, visible)
    return GoalStatus(success=ts > 0 and s == ts, satisfied_conditions=s, total_conditions=ts,
                      goal_condition_fraction=(s / ts) if ts else 0.0)
