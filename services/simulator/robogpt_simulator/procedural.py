"""Procedural episodes for what ALFRED lacks, on ALFRED's floor plans, deterministic for a seed.

The base scene: the floor plan's fixed objects, and one instance of each pickupable type its
objects.json lists, put on (or in) a fixed receptacle that accepts it (ALFRED's accept table),
chosen by the seed. Then, per `ProceduralSpec.kind`:

- hidden_in_container: the object goes inside a (closed) `container_type`; goal: hold it.
- n_objects: `count` instances of `object_type` spread over accepting receptacles; goal: all of
  them in/on one `parent_type`.
- no_appliance: every `remove_type` instance taken out (Microwave, SinkBasin, DeskLamp, ...); goal:
  ALFRED's conditions for `task_type`. Without a microwave, a StoveKnob switched on heats what its
  burner holds (directly or in a Pan/Pot); without a sink basin, a faucet cleans the nearest bathtub
  basin (dynamics.py). Each burner gets a knob in front of it: ALFRED never names knobs, so their
  positions are synthesised, not measured.
- compound: the parts' objects and goals together, in order (goal kind "compound").
"""

from __future__ import annotations

import random

from robogpt_shared.contracts.simulator import GoalSpec, InvalidProceduralSpec, ProceduralSpec
from robogpt_shared.ontology import canonical_type, load_ontology

from robogpt_simulator.episode import TASK_TYPES, Episode, _Init, build_world
from robogpt_simulator.scene import FloorPlan, load_floor_plan
from robogpt_simulator.world import CONTAINERS, World, new_object

Vec3 = tuple[float, float, float]


def _type(name: str | None, what: str) -> str:
    t = canonical_type(name or "")
    if t is None:
        raise InvalidProceduralSpec(f"{what}: unknown object type {name!r}")
    return t


def _spot(rng: random.Random, plan: FloorPlan, recep_type: str, obj_type: str) -> Vec3 | None:
    from robogpt_simulator.geometry3d import box_for

    cands = [f for f in plan.fixed if f.object_type == recep_type]
    if not cands:
        return None
    f = rng.choice(cands)
    box = box_for(f.object_type, f.position, f.interaction_pose[2] if f.interaction_pose else None)
    if f.object_type in CONTAINERS or f.object_type.endswith("Basin"):
        y = max(box.lo[1] + 0.02, 0.05)  # on the container's own floor, above the room's
    else:
        y = box.hi[1]
    mx = min(0.06, (box.hi[0] - box.lo[0]) / 3)
    mz = min(0.06, (box.hi[2] - box.lo[2]) / 3)
    return (round(rng.uniform(box.lo[0] + mx, box.hi[0] - mx), 3), round(y, 3),
            round(rng.uniform(box.lo[2] + mz, box.hi[2] - mz), 3))


def _accepting(plan: FloorPlan, obj_type: str, exclude: frozenset[str]) -> list[str]:
    onto = load_ontology()
    present = sorted({f.object_type for f in plan.fixed} - exclude)
    return [r for r in present if onto.accepts(r, obj_type) and r not in CONTAINERS]


def _base_movables(rng: random.Random, plan: FloorPlan, removed: frozenset[str]) -> list[tuple[str, Vec3]]:
    onto = load_ontology()
    out = []
    for t in sorted(set(plan.object_types)):
        info = onto.objects.get(t)
        if info is None or not info.pickupable or t.endswith("Sliced") or t in removed:
            continue
        receps = _accepting(plan, t, removed)
        if receps:
            pos = _spot(rng, plan, rng.choice(receps), t)
            if pos is not None:
                out.append((t, pos))
    return out


def _apply_part(spec: ProceduralSpec, rng: random.Random, plan: FloorPlan, movables: list, removed) -> GoalSpec:
    if spec.kind == "hidden_in_container":
        obj = _type(spec.object_type, "object_type")
        cont = _type(spec.container_type, "container_type")
        if cont not in CONTAINERS or not any(f.object_type == cont for f in plan.fixed):
            raise InvalidProceduralSpec(f"{plan.name} has no closable {cont}")
        movables[:] = [m for m in movables if m[0] != obj]
        movables.append((obj, _spot(rng, plan, cont, obj)))
        return GoalSpec(kind="fetch_from_container", object_type=obj, container_type=cont)
    if spec.kind == "n_objects":
        obj = _type(spec.object_type, "object_type")
        parent = _type(spec.parent_type, "parent_type")
        if not 3 <= spec.count <= 5:
            raise InvalidProceduralSpec("n_objects needs count 3-5")
        if not any(f.object_type == parent for f in plan.fixed):
            raise InvalidProceduralSpec(f"{plan.name} has no {parent}")
        receps = [r for r in _accepting(plan, obj, removed) if r != parent]
        if not receps:
            raise InvalidProceduralSpec(f"nowhere in {plan.name} to put {obj}")
        movables[:] = [m for m in movables if m[0] != obj]
        for _ in range(spec.count):
            movables.append((obj, _spot(rng, plan, rng.choice(receps), obj)))
        return GoalSpec(kind="n_in_receptacle", object_type=obj, parent_type=parent, count=spec.count)
    if spec.kind == "no_appliance":
        if spec.task_type not in TASK_TYPES:
            raise InvalidProceduralSpec(f"no_appliance needs an ALFRED task_type, got {spec.task_type!r}")
        obj = _type(spec.object_type, "object_type")
        if not any(m[0] == obj for m in movables):
            receps = _accepting(plan, obj, removed)
            if not receps:
                raise InvalidProceduralSpec(f"nowhere in {plan.name} to put {obj}")
            movables.append((obj, _spot(rng, plan, rng.choice(receps), obj)))
        lamp = spec.parent_type if spec.task_type == "look_at_obj_in_light" else None
        parent = None if lamp else _type(spec.parent_type, "parent_type")
        return GoalSpec(kind="alfred", task_type=spec.task_type, object_type=obj, parent_type=parent,
                        toggle_type=_type(lamp, "lamp") if lamp else None)
    raise InvalidProceduralSpec("compound parts cannot nest")


def _add_knobs(world: World) -> None:
    for burner in [o for o in world.live() if o.object_type == "StoveBurner"]:
        x, y, z = burner.position
        world.add(new_object("StoveKnob", (x, y + 0.05, z + 0.0), fixed=True))


def build_procedural(spec: ProceduralSpec, seed: int) -> Episode:
    plan = load_floor_plan(spec.floor_plan)
    rng = random.Random(f"{seed}:{spec.model_dump_json()}")
    removed = frozenset(_type(t, "remove_type") for t in spec.remove_type)
    movables = _base_movables(rng, plan, removed)
    parts = spec.parts if spec.kind == "compound" else [spec]
    if spec.kind == "compound" and not parts:
        raise InvalidProceduralSpec("compound needs parts")
    goals = [_apply_part(p, rng, plan, movables, removed) for p in parts]
    cells = sorted(plan.reachable)
    cx, cz = rng.choice(cells)
    init = _Init(x=cx * 0.25, z=cz * 0.25, rotation=rng.choice((0, 90, 180, 270)), horizon=30)
    world = build_world(plan, [m for m in movables if m[1] is not None], init, removed_types=removed)
    if not any(o.object_type == "Microwave" for o in world.live()):
        _add_knobs(world)
    goal = goals[0] if len(goals) == 1 else GoalSpec(kind="compound", parts=goals)
    return Episode(plan.name, world, goal, describe(goal), [], f"procedural:{spec.kind}:{seed}")


def describe(goal: GoalSpec) -> str:
    if goal.kind == "fetch_from_container":
        return f"Get the {goal.object_type} out of the {goal.container_type}."
    if goal.kind == "n_in_receptacle":
        return f"Put {goal.count} {goal.object_type}s in the {goal.parent_type}."
    if goal.kind == "compound":
        return " Then ".join(describe(p) for p in goal.parts)
    return f"{goal.task_type}: {goal.object_type} -> {goal.parent_type or goal.toggle_type}"
