"""An episode from ALFRED's traj_data.json: floor plan, initial state, goal, expert path length.

The initial state follows ALFRED's scene restore (env/thor_env.py `reset` + `restore_scene`):
`object_poses` place the movable objects, `object_toggles` set toggle states, `dirty_and_empty`
dirties the dirtyable objects, `init_action` (TeleportFull) places the agent. Each movable object's
parent receptacle is the smallest receptacle box that holds its position.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError
from robogpt_shared.contracts.simulator import CorruptTrajectory, GoalSpec

from robogpt_simulator.geometry3d import parse_object_id
from robogpt_simulator.scene import MAX_COORD, FloorPlan, load_floor_plan, named_statics, walked_cells
from robogpt_simulator.world import CONTAINERS, DIRTYABLE, OPEN_AT_START, Agent, SimObject, World, new_object

AGENT_EYE_OFFSET = 0.675  # AI2-THOR: the camera sits this far above the agent's centre (y ~ 0.901)
TASK_TYPES = (
    "pick_and_place_simple", "look_at_obj_in_light", "pick_clean_then_place_in_recep",
    "pick_heat_then_place_in_recep", "pick_cool_then_place_in_recep", "pick_two_obj_and_place",
    "pick_and_place_with_movable_recep",
)


class _Loose(BaseModel):
    model_config = ConfigDict(extra="ignore")


Coord = Annotated[float, Field(ge=-MAX_COORD, le=MAX_COORD, allow_inf_nan=False)]  # metres; a house is smaller


class _Vec(_Loose):
    x: Coord
    y: Coord
    z: Coord


class _Pose(_Loose):
    objectName: str = Field(min_length=1)
    position: _Vec


class _Toggle(_Loose):
    objectType: str
    isOn: bool


class _Init(_Loose):
    x: Coord
    z: Coord
    y: Coord = 0.9010459
    rotation: Annotated[float, Field(allow_inf_nan=False)] = 0.0
    horizon: Annotated[float, Field(allow_inf_nan=False)] = 30.0


class _Scene(_Loose):
    floor_plan: str
    object_poses: list[_Pose]
    object_toggles: list[_Toggle] = []
    dirty_and_empty: bool = False
    init_action: _Init


class _Params(_Loose):
    object_target: str = ""
    parent_target: str = ""
    mrecep_target: str = ""
    toggle_target: str = ""
    object_sliced: bool = False


class _Traj(_Loose):
    task_type: str
    pddl_params: _Params
    scene: _Scene
    plan: dict[str, Any] = {}
    task_id: str | None = None
    turk_annotations: dict[str, Any] = {}


@dataclass
class Episode:
    scene: str
    world: World
    goal: GoalSpec
    goal_text: str | None
    expert_actions: list[dict[str, Any]] = field(default_factory=list)
    source: str | None = None

    @property
    def expert_path_length(self) -> int | None:
        return len(self.expert_actions) or None


def parse_traj(raw: Any) -> _Traj:
    if not isinstance(raw, dict):
        raise CorruptTrajectory("traj_data must be a JSON object")
    try:
        traj = _Traj.model_validate(raw)
    except ValidationError as exc:
        errs = [{"loc": ".".join(map(str, e["loc"])), "msg": e["msg"]} for e in exc.errors()[:5]]
        raise CorruptTrajectory("traj_data.json is missing or has malformed fields", detail=errs) from None
    if traj.task_type not in TASK_TYPES:
        raise CorruptTrajectory(f"unknown task_type {traj.task_type!r}", detail={"known": list(TASK_TYPES)})
    low = traj.plan.get("low_actions", [])
    if not isinstance(low, list) or not all(isinstance(a, dict) and isinstance(a.get("api_action"), dict) for a in low):
        raise CorruptTrajectory("plan.low_actions must be a list of {api_action: {...}}")
    return traj


def episode_from_traj(raw: Any, *, source: str | None = None) -> Episode:
    traj = parse_traj(raw)
    plan = load_floor_plan(traj.scene.floor_plan)
    movables = [(p.objectName.split("_")[0], (p.position.x, p.position.y, p.position.z)) for p in traj.scene.object_poses]
    low = traj.plan.get("low_actions", [])
    init = traj.scene.init_action
    world = build_world(plan, movables, init,
                        statics=named_statics(low, {f.object_id for f in plan.fixed}, movables),
                        cells=walked_cells(init.x, init.z, init.rotation, low))
    for t in traj.scene.object_toggles:
        for o in world.live():
            if o.object_type == t.objectType and o.toggleable:
                o.is_toggled = t.isOn
    if traj.scene.dirty_and_empty:
        for o in world.live():
            if o.object_type in DIRTYABLE:
                o.is_dirty = True
    p = traj.pddl_params
    goal = GoalSpec(kind="alfred", task_type=traj.task_type, object_type=p.object_target or None,
                    parent_type=p.parent_target or None, mrecep_type=p.mrecep_target or None,
                    toggle_type=p.toggle_target or None, sliced=p.object_sliced)
    anns = traj.turk_annotations.get("anns") or []
    text = anns[0].get("task_desc") if anns and isinstance(anns[0], dict) else None
    return Episode(plan.name, world, goal, text, list(low), source)


def build_world(plan: FloorPlan, movables: list[tuple[str, tuple[float, float, float]]], init: _Init | None,
                *, removed_types: frozenset[str] = frozenset(), statics: dict[str, str] | None = None,
                cells: frozenset[tuple[int, int]] = frozenset()) -> World:
    """`statics`: fixed objects (id -> type) the task names beyond the floor plan's; `cells`: reachable
    cells it adds (the agent's start cell always is one)."""
    objects: dict[str, SimObject] = {}
    if init is None:
        x, z = plan_start(plan)
        agent = Agent(x, z, 0, 30, 0.9010459 + AGENT_EYE_OFFSET)
    else:
        agent = Agent(init.x, init.z, round(init.rotation) % 360, round(init.horizon), init.y + AGENT_EYE_OFFSET)
    start = (round(agent.x / 0.25), round(agent.z / 0.25))
    world = World(plan, objects, agent, extra_cells=cells | {start})
    for f in plan.fixed:
        if f.object_type in removed_types:
            continue
        world.add(new_object(f.object_type, f.position, fixed=True, object_id=f.object_id,
                             facing=f.interaction_pose[2] if f.interaction_pose else None))
    for oid, obj_type in (statics or {}).items():
        if obj_type not in removed_types and world.resolve(oid) is None:
            world.add(new_object(obj_type, parse_object_id(oid)[1], fixed=True, object_id=oid))
    for obj_type, pos in movables:
        if obj_type in removed_types:
            continue
        world.add(new_object(obj_type, pos, fixed=False))
    for o in world.live():
        o.is_open = o.object_type in OPEN_AT_START
    assign_parents(world)
    return world


def plan_start(plan: FloorPlan) -> tuple[float, float]:
    cells = sorted(plan.reachable)
    cx = sum(c[0] for c in cells) / len(cells)
    cz = sum(c[1] for c in cells) / len(cells)
    best = min(cells, key=lambda c: ((c[0] - cx) ** 2 + (c[1] - cz) ** 2, c))
    return best[0] * 0.25, best[1] * 0.25


def assign_parents(world: World) -> None:
    """Each movable object goes in the closable container that strictly holds it (the nearest, if
    several), else the smallest receptacle box around its position, else it stays on the floor."""
    receptacles = [o for o in world.live() if o.receptacle]
    for obj in world.live():
        if obj.fixed:
            continue
        x, y, z = obj.position
        cands = [r for r in receptacles if r is not obj and not (not r.fixed and r.position[1] > y - 0.005)
                 and _holds(r, x, y, z)]
        closable = [r for r in cands if r.openable and r.object_type in CONTAINERS]
        if closable:  # double-door cabinets overlap: AI2-THOR ids sit at the hinge, take the nearest
            best = min(closable, key=lambda r: (r.position[0] - x) ** 2 + (r.position[2] - z) ** 2)
        else:
            best = min(cands, key=lambda r: r.box.footprint, default=None)
        if best is not None:
            best.children.append(obj.object_id)
            obj.parent = best.object_id


def _holds(r: SimObject, x: float, y: float, z: float) -> bool:
    """Closed-able containers hold what is strictly inside (resting in the lower half of a drawer,
    cabinet or microwave); surfaces hold what sits on or a little above them."""
    lo, hi = r.box.lo, r.box.hi
    if r.openable and r.object_type in CONTAINERS:
        top = hi[1] if r.object_type == "Fridge" else min(hi[1], (lo[1] + hi[1]) / 2 + 0.02)
        return r.box.contains_xz(x, z) and max(lo[1], 0.03) <= y <= top  # not lying on the room's floor
    # floor furniture's height is nominal (a dining table is 0.7-1.0 m): allow more slack above it
    slack = 0.35 if r.fixed and r.box.lo[1] <= 0.01 else 0.12
    if r.box.contains_xz(x, z, margin=0.08) and lo[1] - 0.05 <= y <= hi[1] + slack:
        return True
    # furniture and counters recorded by their top surface: an object resting at exactly that height
    # is on it even past our nominal footprint (their real sizes vary)
    return r.fixed and r.position[1] > 0.3 and abs(y - r.position[1]) < 0.02 and r.box.contains_xz(x, z, margin=0.35)
