"""Walls where the floor plan cannot be walked and nothing is drawn.

ALFRED's floor plans are not rectangles: an L-shaped room, a kitchen island's counter run, a
bathroom's partition are places the agent cannot stand on, yet the renderer's room is the reachable
area's bounding box and only objects are drawn. Without this, an agent sees open floor where
MoveAhead then fails: an invisible wall. Every unreachable 0.25 m cell inside the bounding box that
lies more than `FURNITURE_CLEARANCE` from the footprint of every fixed object (furniture accounts
for the cells near it) becomes a floor-to-ceiling block; adjacent cells merge into rectangles. A
block reaches `HALF` past its cells' centres towards open floor, so the lattice points beside it
stay clear of a 0.15 m clearance even on a 5 cm map (0.25 - HALF - 0.025 > 0.15), and half a cell
towards a neighbouring block, so walls have no slits.
"""

from __future__ import annotations

import numpy as np

from robogpt_simulator.scene import GRID
from robogpt_simulator.world import World

FURNITURE_CLEARANCE = 0.3
HALF = 0.05
_CACHE: dict[str, list[tuple[tuple[float, float, float], tuple[float, float, float]]]] = {}


def wall_blocks(world: World, height: float) -> list[tuple[tuple[float, float, float], tuple[float, float, float]]]:
    """(lo, hi) boxes of the floor plan's wall blocks (cached per floor plan and start cell: furniture does not move)."""
    key = f"{world.floor_plan.name}:{height}:{sorted(world.extra_cells)}"
    if key not in _CACHE:
        _CACHE[key] = _blocks(world, height)
    return _CACHE[key]


def _blocks(world: World, height: float):
    reachable = world.floor_plan.reachable | world.extra_cells
    if not reachable:
        return []
    cells = np.array(sorted(reachable))
    (i0, j0), (i1, j1) = cells.min(axis=0), cells.max(axis=0)
    furniture = [o.box for o in world.objects.values() if o.fixed and not o.removed]
    wall = np.zeros((i1 - i0 + 1, j1 - j0 + 1), bool)
    for i in range(i0, i1 + 1):
        for j in range(j0, j1 + 1):
            if (i, j) in reachable:
                continue
            x, z = i * GRID, j * GRID
            if any(b.lo[0] - FURNITURE_CLEARANCE <= x <= b.hi[0] + FURNITURE_CLEARANCE and
                   b.lo[2] - FURNITURE_CLEARANCE <= z <= b.hi[2] + FURNITURE_CLEARANCE for b in furniture):
                continue
            wall[i - i0, j - j0] = True
    def reach(cells: np.ndarray) -> float:  # how far a side goes: to meet the next block, or HALF
        return GRID / 2 if cells.size and cells.all() else HALF

    def side(i_lo: int, i_hi: int, j_lo: int, j_hi: int) -> np.ndarray:
        if i_lo < i0 or j_lo < j0 or i_hi > i1 or j_hi > j1:
            return np.zeros(0, bool)
        return wall[i_lo - i0:i_hi - i0 + 1, j_lo - j0:j_hi - j0 + 1]

    out = []
    for a, b, c, d in _rectangles(wall, i0, j0):
        out.append(((a * GRID - reach(side(a - 1, a - 1, c, d)), 0.0, c * GRID - reach(side(a, b, c - 1, c - 1))),
                    (b * GRID + reach(side(b + 1, b + 1, c, d)), height, d * GRID + reach(side(a, b, d + 1, d + 1)))))
    return out


def _rectangles(mask: np.ndarray, i0: int, j0: int) -> list[tuple[int, int, int, int]]:
    """Greedy cover of the set cells by rectangles: (i_lo, i_hi, j_lo, j_hi) in lattice units."""
    left = mask.copy()
    out = []
    for i in range(left.shape[0]):
        for j in range(left.shape[1]):
            if not left[i, j]:
                continue
            j_end = j
            while j_end + 1 < left.shape[1] and left[i, j_end + 1]:
                j_end += 1
            i_end = i
            while i_end + 1 < left.shape[0] and left[i_end + 1, j:j_end + 1].all():
                i_end += 1
            left[i:i_end + 1, j:j_end + 1] = False
            out.append((i + i0, i_end + i0, j + j0, j_end + j0))
    return out
