"""ALFRED's 120 floor plans, built from the layouts shipped as package data, and what a task adds.

A floor plan holds what does not change between tasks, from ALFRED's layouts for all 120 floor
plans: the reachable 0.25 m grid (layout.npy, computed with the default object placement), the
object types present (objects.json), and the fixed objects with their ids, positions and the agent
pose ALFRED's expert interacts with them from (openable.json).

A task's own traj_data.json completes its world (`walked_cells`, `named_statics`, used by
episode.py): the cells its expert stands on (AI2-THOR accepted them under this task's object
placement) and the fixed objects its expert actions name that openable.json lacks (faucets, lamps,
some bins, burners, ...). So any floor plan works from its layouts and the task alone.

`scene_catalog.json` (data/alfred_traj/build.py) may add what other trajectories of a floor plan
named: their fixed objects and walked cells. It is mined from train trajectories that no shipped
split holds, and never from the held-out floor plans (`HELD_OUT_FLOOR_PLANS`), which therefore get
the layouts and their own task file only, as ALFRED's unseen floor plans do.
Movable objects come from each task's `object_poses`, not from here.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from functools import cache, cached_property
from importlib import resources

import numpy as np
from robogpt_shared.contracts.simulator import UnknownScene

from robogpt_simulator.geometry3d import Vec3, parse_object_id

GRID = 0.25
# Train floor plans left out of everything mined from trajectories (the catalog, the agent's priors);
# their trajectories ship as the unseen_dev / unseen_test splits (data/alfred_traj/README.md)
HELD_OUT_FLOOR_PLANS = {"unseen_dev": ("FloorPlan5", "FloorPlan210", "FloorPlan305", "FloorPlan420"),
                        "unseen_test": ("FloorPlan30", "FloorPlan220", "FloorPlan310", "FloorPlan430")}
HELD_OUT = frozenset(plan for plans in HELD_OUT_FLOOR_PLANS.values() for plan in plans)
_STEP = {0: (0, 1), 90: (1, 0), 180: (0, -1), 270: (-1, 0)}  # MoveAhead's cell offset per facing
MAX_COORD = 100.0  # metres: no coordinate of an ALFRED house is further out (they are within +-10)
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


def walked_cells(x: float, z: float, rotation: float, low_actions: list[dict]) -> frozenset[tuple[int, int]]:
    """The grid cells ALFRED's expert stands on, from its start pose: MoveAhead is one cell along the facing."""
    i, j, rot = round(x / GRID), round(z / GRID), round(rotation) % 360
    cells = {(i, j)}
    for act in low_actions:
        name = act["api_action"].get("action")
        if name == "MoveAhead" and rot in _STEP:
            i, j = i + _STEP[rot][0], j + _STEP[rot][1]
            cells.add((i, j))
        elif name in ("RotateLeft", "RotateRight"):
            rot = (rot + (90 if name == "RotateRight" else -90)) % 360
    return frozenset(cells)


def named_statics(low_actions: list[dict], known: set[str],
                  movables: list[tuple[str, Vec3]]) -> dict[str, str]:
    """id -> type of the fixed objects the expert's actions name that are not in `known` (the floor
    plan's openable.json ids) and are not one of the task's movable objects or a slice of one. An id
    whose coordinates lie outside any house (not finite, or past MAX_COORD) names nothing."""
    out: dict[str, str] = {}
    for act in low_actions:
        api = act["api_action"]
        for key in ("objectId", "receptacleObjectId"):
            oid = api.get(key)
            parsed = parse_object_id(oid) if isinstance(oid, str) else None
            if parsed is None or oid in known or "_" in oid.split("|")[-1]:  # Type|x|y|z|TypeSliced_i
                continue
            if not all(math.isfinite(v) and abs(v) <= MAX_COORD for v in parsed[1]):
                continue
            if any(t == oid.split("|")[0] and all(abs(a - b) < 0.006 for a, b in zip(p, parsed[1])) for t, p in movables):
                continue
            out[oid] = parsed[0]
    return out


def slice_count(sliced_type: str) -> int:
    """How many pieces a sliceable breaks into (as many as ALFRED's expert ever picks from, at least 1)."""
    return int(catalog()["slice_counts"].get(sliced_type, 1))
