"""ALFRED's 120 floor plans, built from the layouts shipped as package data.

A floor plan holds what does not change between tasks: the reachable 0.25 m grid (layout.npy, completed by the cells ALFRED's
expert stands on in other trajectories of the same floor plan: layout.npy was computed with the
default object placement, `scene_catalog.json`),
the object types present (objects.json), and the fixed objects with their ids, positions and the
agent pose ALFRED's expert interacts with them from (openable.json), completed by the fixed objects
ALFRED's expert actions name that openable.json lacks (faucets, lamps, some bins, burners, ...;
`scene_catalog.json`, mined from the ALFRED trajectories by data/alfred_traj/build.py).
Movable objects come from each task's `object_poses`, not from here.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from functools import cache, cached_property
from importlib import resources

import numpy as np
from robogpt_shared.contracts.simulator import UnknownScene

from robogpt_simulator.geometry3d import Vec3, parse_object_id

GRID = 0.25
_NAME = re.compile(r"^FloorPlan(\d{1,3})$")


@dataclass(frozen=True)
class FixedObject:
    object_id: str
    object_type: str
    position: Vec3
    interaction_pose: tuple[float, float, int, int] | None  # x, z, rotation, horizon


@dataclass(frozen=True)
class FloorPlan:
    name: str
    reachable: frozenset[tuple[int, int]]  # grid cells (round(x / 0.25), round(z / 0.25))
    object_types: tuple[str, ...]
    fixed: tuple[FixedObject, ...]

    def is_reachable(self, x: float, z: float) -> bool:
        return (round(x / GRID), round(z / GRID)) in self.reachable

    @cached_property
    def bounds(self) -> tuple[float, float, float, float]:
        xs = [c[0] * GRID for c in self.reachable]
        zs = [c[1] * GRID for c in self.reachable]
        return min(xs), max(xs), min(zs), max(zs)


def _data():
    return resources.files("robogpt_simulator").joinpath("data")


@cache
def catalog() -> dict:
    return json.loads(_data().joinpath("scene_catalog.json").read_text())


@cache
def floor_plan_names() -> tuple[str, ...]:
    names = {p.name.split("-")[0] for p in _data().joinpath("layouts").iterdir() if p.name.endswith("-layout.npy")}
    return tuple(sorted(names, key=lambda n: int(n[9:])))


def normalise_name(scene: str | int) -> str:
    name = f"FloorPlan{scene}" if isinstance(scene, int) or str(scene).isdigit() else str(scene)
    if not _NAME.match(name) or name not in floor_plan_names():
        raise UnknownScene(f"unknown floor plan {scene!r}", detail={"known": "FloorPlan1-30, 201-230, 301-330, 401-430"})
    return name


@cache
def load_floor_plan(scene: str | int) -> FloorPlan:
    name = normalise_name(scene)
    layouts = _data().joinpath("layouts")
    with layouts.joinpath(f"{name}-layout.npy").open("rb") as fh:
        grid = np.load(fh)
    cells = {(round(x / GRID), round(z / GRID)) for x, z in grid.tolist()}
    cells |= {(int(c[0]), int(c[1])) for c in catalog()["extra_cells"].get(name, [])}
    reachable = frozenset(cells)
    types = tuple(json.loads(layouts.joinpath(f"{name}-objects.json").read_text()))
    openable = json.loads(layouts.joinpath(f"{name}-openable.json").read_text())
    fixed: dict[str, FixedObject] = {}
    for oid, pose in openable.items():
        parsed = parse_object_id(oid)
        if parsed is None:
            continue
        fixed[oid] = FixedObject(oid, parsed[0], parsed[1], (float(pose[0]), float(pose[1]), int(pose[2]), int(pose[3])))
    for oid, obj_type in catalog()["statics"].get(name, {}).items():
        parsed = parse_object_id(oid)
        if parsed is not None and oid not in fixed:
            fixed[oid] = FixedObject(oid, obj_type, parsed[1], None)
    return FloorPlan(name, reachable, types, tuple(fixed.values()))


def slice_count(sliced_type: str) -> int:
    """How many pieces a sliceable breaks into (as many as ALFRED's expert ever picks from, at least 1)."""
    return int(catalog()["slice_counts"].get(sliced_type, 1))
