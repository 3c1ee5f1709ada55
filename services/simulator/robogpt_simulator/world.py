"""The mutable state of one episode: objects, containment, the agent, ALFRED's heat/cool/clean sets.

Every object has an AI2-THOR id, a type, a position and a box (geometry3d), its direct parent
receptacle and its direct contents, and the flags ALFRED's tasks read (open, toggled, sliced, dirty).
`heated` / `cooled` / `cleaned` are the sets ALFRED's ThorEnv keeps (env/thor_env.py update_states):
they, not temperatures, decide the heat / cool / clean goal conditions.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field

from robogpt_shared.geometry import Pose
from robogpt_shared.ontology import load_ontology

from robogpt_simulator.geometry3d import Box, Vec3, box_for, make_object_id, parse_object_id
from robogpt_simulator.scene import FloorPlan

ID_TOLERANCE = 0.0051  # an id's coordinates are rounded to 0.01 m
# AI2-THOR 2.1 lets the agent open these too (the ontology follows ALFRED's OPENABLE_CLASS_LIST)
EXTRA_OPENABLE = frozenset({"Laptop"})
EXTRA_TOGGLEABLE = frozenset({"StoveKnob"})  # AI2-THOR toggles knobs; ALFRED never does
OPEN_AT_START = frozenset({"Laptop", "Box"})  # as AI2-THOR 2.1 loads them (the expert never opens these)
DIRTYABLE = frozenset({"Bowl", "Cloth", "Cup", "Mug", "Pan", "Plate", "Pot"})
CONTAINERS = frozenset({"Cabinet", "Drawer", "Fridge", "Microwave", "Safe", "Box", "GarbageCan", "LaundryHamper"})


@dataclass(slots=True)
class SimObject:
    object_id: str
    object_type: str
    position: Vec3
    facing: int | None
    fixed: bool
    id_position: Vec3
    box: Box = field(init=False)
    parent: str | None = None
    children: list[str] = field(default_factory=list)
    is_open: bool = False
    is_toggled: bool = False
    is_sliced: bool = False
    is_dirty: bool = False
    removed: bool = False

    def __post_init__(self) -> None:
        self.box = box_for(self.object_type, self.position, self.facing)

    def move(self, pos: Vec3) -> None:
        self.position = pos
        self.box = box_for(self.object_type, pos, self.facing)

    # ontology flags
    @property
    def info(self):
        return load_ontology().objects.get(self.object_type)

    @property
    def pickupable(self) -> bool:
        info = self.info
        return (not self.fixed) if info is None else info.pickupable

    @property
    def receptacle(self) -> bool:
        info = self.info
        return bool(info and info.receptacle)

    @property
    def openable(self) -> bool:
        info = self.info
        return bool(info and info.openable) or self.object_type in EXTRA_OPENABLE

    @property
    def toggleable(self) -> bool:
        info = self.info
        return bool(info and info.toggleable) or self.object_type in EXTRA_TOGGLEABLE

    @property
    def sliceable(self) -> bool:
        info = self.info
        return bool(info and info.sliceable)


@dataclass(slots=True)
class Agent:
    x: float
    z: float
    rotation: int
    horizon: int
    camera_height: float

    def pose(self) -> Pose:
        return Pose(x=self.x, z=self.z, rotation=self.rotation, horizon=self.horizon, camera_height=self.camera_height)


@dataclass
class World:
    floor_plan: FloorPlan
    objects: dict[str, SimObject]
    agent: Agent
    held: str | None = None
    heated: set[str] = field(default_factory=set)
    cooled: set[str] = field(default_factory=set)
    cleaned: set[str] = field(default_factory=set)
    extra_cells: frozenset[tuple[int, int]] = frozenset()  # e.g. the start cell (TeleportFull put the agent there)

    def is_reachable(self, x: float, z: float) -> bool:
        return self.floor_plan.is_reachable(x, z) or (round(x / 0.25), round(z / 0.25)) in self.extra_cells

    def clone(self) -> World:
        return World(self.floor_plan, copy.deepcopy(self.objects), copy.copy(self.agent), self.held,
                     set(self.heated), set(self.cooled), set(self.cleaned), self.extra_cells)

    def live(self) -> list[SimObject]:
        return [o for o in self.objects.values() if not o.removed]

    def resolve(self, object_id: str) -> SimObject | None:
        """The live object with this id, allowing the id's 0.01 m rounding (AI2-THOR vs our rounding)."""
        obj = self.objects.get(object_id)
        if obj is not None:
            return None if obj.removed else obj
        parsed = parse_object_id(object_id)
        if parsed is None:
            return None
        obj_type, pos = parsed
        suffix = object_id.split("|")[4] if object_id.count("|") == 4 else None
        for o in self.live():
            if o.object_type != obj_type:
                continue
            if suffix is not None and not o.object_id.endswith("|" + suffix):
                continue
            if all(abs(a - b) <= ID_TOLERANCE for a, b in zip(o.id_position, pos)):
                return o
        return None

    def ancestors(self, obj: SimObject) -> list[SimObject]:
        out, cur = [], obj.parent
        while cur is not None:
            parent = self.objects[cur]
            out.append(parent)
            cur = parent.parent
        return out

    def enclosed(self, obj: SimObject) -> bool:
        """Inside a closed container (at any depth): not visible, not reachable."""
        return any(a.openable and not a.is_open and a.object_type in CONTAINERS for a in self.ancestors(obj))

    def is_held(self, obj: SimObject) -> bool:
        if self.held is None:
            return False
        return obj.object_id == self.held or any(a.object_id == self.held for a in self.ancestors(obj))

    def detach(self, obj: SimObject) -> None:
        if obj.parent is not None:
            self.objects[obj.parent].children.remove(obj.object_id)
            obj.parent = None

    def attach(self, obj: SimObject, parent: SimObject) -> None:
        self.detach(obj)
        obj.parent = parent.object_id
        parent.children.append(obj.object_id)

    def add(self, obj: SimObject) -> None:
        oid, n = obj.object_id, 1
        while oid in self.objects:  # two instances rounding to one id: keep both, distinguishable
            oid, n = f"{obj.object_id}#{n}", n + 1
        obj.object_id = oid
        self.objects[oid] = obj

    def nearest_of_type(self, obj_type: str, to: Vec3) -> SimObject | None:
        cands = [o for o in self.live() if o.object_type == obj_type]
        return min(cands, key=lambda o: sum((a - b) ** 2 for a, b in zip(o.position, to)), default=None)


def new_object(obj_type: str, pos: Vec3, *, fixed: bool, facing: int | None = None, object_id: str | None = None) -> SimObject:
    """`id_position`: where the id was computed from (the pose itself, or what a given id encodes), so
    an id that AI2-THOR rounded differently still resolves within ID_TOLERANCE."""
    if object_id is None:
        return SimObject(make_object_id(obj_type, pos), obj_type, pos, facing, fixed, pos)
    parsed = parse_object_id(object_id)
    return SimObject(object_id, obj_type, pos, facing, fixed, parsed[1] if parsed else pos)


def place_on(world: World, obj: SimObject, recep: SimObject) -> None:
    """Put `obj` in/on `recep` where the agent looks (AI2-THOR's placeStationary puts it at the visible
    spot): the centre view ray meets the receptacle's top surface (its floor, for containers and
    basins), clamped inside the footprint, nudged aside for each object already there."""
    world.attach(obj, recep)
    lo, hi = recep.box.lo, recep.box.hi
    inside = recep.object_type in CONTAINERS or recep.object_type.endswith("Basin")
    y = lo[1] + 0.02 if inside else hi[1]
    a = world.agent
    yaw, pitch = math.radians(a.rotation), math.radians(a.horizon)
    fwd = (math.sin(yaw) * math.cos(pitch), -math.sin(pitch), math.cos(yaw) * math.cos(pitch))
    if fwd[1] < -1e-6 and a.camera_height > y:
        t = (y - a.camera_height) / fwd[1]
        x, z = a.x + t * fwd[0], a.z + t * fwd[2]
    else:
        x, z = a.x, a.z
    k = len(recep.children) - 1
    x += 0.08 * math.cos(2.4 * k) * (k > 0)
    z += 0.08 * math.sin(2.4 * k) * (k > 0)
    mx = min(0.05, (hi[0] - lo[0]) / 2)
    mz = min(0.05, (hi[2] - lo[2]) / 2)
    x = min(max(x, lo[0] + mx), hi[0] - mx)
    z = min(max(z, lo[2] + mz), hi[2] - mz)
    _shift_tree(world, obj, (x - obj.position[0], y - obj.position[1], z - obj.position[2]))


def _shift_tree(world: World, obj: SimObject, d: Vec3) -> None:
    obj.move((obj.position[0] + d[0], obj.position[1] + d[1], obj.position[2] + d[2]))
    for cid in obj.children:
        _shift_tree(world, world.objects[cid], d)


def carry(world: World) -> None:
    """Keep the held object (and what it holds) in front of the camera."""
    if world.held is None:
        return
    obj = world.objects[world.held]
    a = world.agent
    yaw = math.radians(a.rotation)
    target = (a.x + 0.45 * math.sin(yaw), a.camera_height - 0.35, a.z + 0.45 * math.cos(yaw))
    _shift_tree(world, obj, tuple(t - p for t, p in zip(target, obj.position)))
