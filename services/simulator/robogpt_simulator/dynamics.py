"""AI2-THOR's low-level actions with ALFRED's rules, on a `World`.

`apply(world, action, target, receptacle)` mutates the world and returns `(success, error_message)`.
A physically impossible action fails with a message (AI2-THOR's `lastActionSuccess` / `errorMessage`)
and leaves the world unchanged. Heat, cool and clean follow ALFRED's ThorEnv.update_states:
ToggleObjectOn on a Microwave heats what every microwave holds, CloseObject on a Fridge cools what
every fridge holds, ToggleObjectOn on a Faucet cleans what the nearest SinkBasin holds. Two
extensions only reachable in procedural scenes (ALFRED's scenes have no knob ids, and always a sink
where they clean): a StoveKnob switched on heats what its burner holds (also inside a Pan/Pot), and
a faucet with no sink basin in the scene cleans the nearest BathtubBasin.
"""

from __future__ import annotations

import math

from robogpt_shared.ontology import load_ontology

from robogpt_simulator.scene import GRID, slice_count
from robogpt_simulator.visibility import is_visible
from robogpt_simulator.world import SimObject, World, carry, new_object, place_on

SPECIFIC_RECEPTACLES = frozenset({
    "CoffeeMachine", "Toaster", "ToiletPaperHanger", "TowelHolder", "HandTowelHolder", "StoveBurner",
    "Plate", "Bowl", "Cup", "Mug", "Pan", "Pot",
})
HORIZON_MIN, HORIZON_MAX, HORIZON_STEP = -30, 60, 15
Outcome = tuple[bool, str]
OK: Outcome = (True, "")


def _fail(msg: str) -> Outcome:
    return False, msg


def move_ahead(world: World) -> Outcome:
    a = world.agent
    yaw = math.radians(a.rotation)
    x, z = a.x + GRID * round(math.sin(yaw)), a.z + GRID * round(math.cos(yaw))
    if not world.is_reachable(x, z):
        return _fail(f"MoveAhead blocked: ({x:.2f}, {z:.2f}) is not a reachable position")
    a.x, a.z = round(x, 4), round(z, 4)
    return OK


def rotate(world: World, degrees: int) -> Outcome:
    world.agent.rotation = (world.agent.rotation + degrees) % 360
    return OK


def look(world: World, degrees: int) -> Outcome:
    h = world.agent.horizon + degrees
    if not HORIZON_MIN <= h <= HORIZON_MAX:
        return _fail(f"horizon {h} outside [{HORIZON_MIN}, {HORIZON_MAX}]")
    world.agent.horizon = h
    return OK


def _reachable(world: World, obj: SimObject, verb: str) -> Outcome:
    if world.enclosed(obj):
        return _fail(f"{obj.object_id} is inside a closed receptacle")
    if not is_visible(world, obj):
        return _fail(f"{obj.object_id} is not visible (out of view or further than 1.5 m)")
    return OK


def pickup(world: World, obj: SimObject) -> Outcome:
    if world.held is not None:
        return _fail(f"Agent's hand is full (holding {world.held})")
    if not obj.pickupable:
        return _fail(f"{obj.object_id} is not pickupable")
    ok = _reachable(world, obj, "pick up")
    if not ok[0]:
        return ok
    world.detach(obj)
    world.held = obj.object_id
    carry(world)
    return OK


def put(world: World, recep: SimObject, named: SimObject | None) -> Outcome:
    if world.held is None:
        return _fail("nothing in hand to put")
    held = world.objects[world.held]
    if named is not None and named.object_id != held.object_id:
        return _fail(f"not holding {named.object_id} (holding {held.object_id})")
    if recep.object_id == held.object_id or world.is_held(recep):
        return _fail("cannot put an object into itself")
    if not recep.receptacle:
        return _fail(f"{recep.object_id} is not a receptacle")
    if recep.openable and not recep.is_open:
        return _fail(f"{recep.object_id} is closed")
    if not accepts(recep, held):
        return _fail(f"{recep.object_type} does not accept {held.object_type}")
    ok = _reachable(world, recep, "put into")
    if not ok[0]:
        return ok
    world.held = None
    place_on(world, held, recep)
    return OK


def accepts(recep: SimObject, obj: SimObject) -> bool:
    """ALFRED's accept list (the ontology), else AI2-THOR's physics: a general receptacle takes any
    pickupable that fits in its footprint. Object-specific receptacles take only their list.
    (ALFRED's list is its task-sampling table; its experts also drop knives in fridges, microwaves
    and bins, which AI2-THOR allows.)"""
    if load_ontology().accepts(recep.object_type, obj.object_type):
        return True
    if recep.object_type in SPECIFIC_RECEPTACLES:
        return False
    r, o = recep.box, obj.box
    r_dims = sorted((r.hi[0] - r.lo[0], r.hi[2] - r.lo[2]))
    o_dims = sorted((o.hi[0] - o.lo[0], o.hi[2] - o.lo[2]))
    return o_dims[0] <= r_dims[0] + 1e-6 and o_dims[1] <= r_dims[1] + 1e-6


def set_open(world: World, obj: SimObject, opened: bool) -> Outcome:
    if not obj.openable:
        return _fail(f"{obj.object_id} is not openable")
    if obj.is_open == opened:
        return _fail(f"{obj.object_id} is already {'open' if opened else 'closed'}")
    ok = _reachable(world, obj, "open")
    if not ok[0]:
        return ok
    obj.is_open = opened
    if not opened and obj.object_type == "Fridge":
        for fridge in (o for o in world.live() if o.object_type == "Fridge"):
            world.cooled |= set(fridge.children)
    return OK


def set_toggle(world: World, obj: SimObject, on: bool) -> Outcome:
    if not obj.toggleable:
        return _fail(f"{obj.object_id} is not toggleable")
    if obj.is_toggled == on:
        return _fail(f"{obj.object_id} is already {'on' if on else 'off'}")
    ok = _reachable(world, obj, "toggle")
    if not ok[0]:
        return ok
    obj.is_toggled = on
    if on and obj.object_type == "Microwave":
        for mw in (o for o in world.live() if o.object_type == "Microwave"):
            world.heated |= set(mw.children)
    if on and obj.object_type == "StoveKnob":  # procedural scenes without a microwave
        burner = world.nearest_of_type("StoveBurner", obj.position)
        if burner is not None:
            for cid in burner.children:
                world.heated |= {cid, *world.objects[cid].children}
    if on and obj.object_type == "Faucet":
        basin = world.nearest_of_type("SinkBasin", obj.position) or world.nearest_of_type("BathtubBasin", obj.position)
        if basin is not None:
            world.cleaned |= set(basin.children)
            for cid in basin.children:
                world.objects[cid].is_dirty = False
    return OK


def slice_object(world: World, obj: SimObject) -> Outcome:
    held = world.objects[world.held] if world.held else None
    if held is None or "Knife" not in held.object_type:
        return _fail("SliceObject needs a Knife or ButterKnife in hand")
    if not obj.sliceable or obj.is_sliced:
        return _fail(f"{obj.object_id} cannot be sliced")
    ok = _reachable(world, obj, "slice")
    if not ok[0]:
        return ok
    kind = "EggCracked" if obj.object_type == "Egg" else f"{obj.object_type}Sliced"
    parent = world.objects[obj.parent] if obj.parent else None
    world.detach(obj)
    obj.removed = obj.is_sliced = True
    n = slice_count(kind)
    for i in range(n):
        dx = (i - (n - 1) / 2) * 0.02
        piece = new_object(kind, (obj.position[0] + dx, obj.position[1], obj.position[2]), fixed=False,
                           object_id=f"{obj.object_id}|{kind}_{i}")
        piece.is_sliced = True
        world.add(piece)
        if parent is not None:
            world.attach(piece, parent)
    return OK
