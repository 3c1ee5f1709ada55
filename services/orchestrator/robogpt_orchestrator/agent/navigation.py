"""Path planning on the semantic map's obstacle channel, over AI2-THOR's 0.25 m lattice and 4 headings.

A lattice point (i, j) stands for world (0.25 i, 0.25 j). It is blocked when an obstacle cell of the
map lies within `clearance` of it, or when a MoveAhead into it failed (the agent remembers bumps);
unseen cells count as free (optimistic planning, re-planned as the map fills). States are
(i, j, heading) with heading h facing rotation 90 h (0 = +z, 1 = +x); MoveAhead, RotateLeft and
RotateRight cost 1 each, and Dijkstra runs from the agent's state until it pops a goal state.

A goal for "look at a target" is a state whose position sees some target cell within `reach`
metres and inside the camera's horizontal field of view (±`half_fov` degrees of the heading).
"""

from __future__ import annotations

import base64
import heapq
import math
import zlib
from dataclasses import dataclass, field

import numpy as np

from robogpt_shared.contracts.perception import MapResponse
from robogpt_shared.geometry import Pose

GRID = 0.25
HEADINGS = ((0, 1), (1, 0), (0, -1), (-1, 0))  # (di, dj) per heading 0..3
EYE = 1.576


def heading_of(rotation: float) -> int:
    return int(round(rotation / 90.0)) % 4


def lattice_of(pose: Pose) -> tuple[int, int]:
    return round(pose.x / GRID), round(pose.z / GRID)


@dataclass
class MapView:
    """The decoded map: channel index by name, the grid, and world <-> cell conversion."""

    channels: dict[str, int]
    grid: np.ndarray  # (C, M, M) uint8
    resolution: float
    size: int
    origin: tuple[float, float]

    @classmethod
    def from_response(cls, m: MapResponse) -> MapView:
        flat = np.unpackbits(np.frombuffer(zlib.decompress(base64.b64decode(m.grid)), np.uint8))
        grid = flat[: len(m.channels) * m.size * m.size].reshape(len(m.channels), m.size, m.size)
        return cls({c: i for i, c in enumerate(m.channels)}, grid, m.resolution, m.size, m.origin or (0.0, 0.0))

    def cell_xz(self, rows: np.ndarray, cols: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        half = self.size / 2
        x = self.origin[0] + (cols - half + 0.5) * self.resolution
        z = self.origin[1] + (rows - half + 0.5) * self.resolution
        return x, z

    def points(self, channel: str) -> np.ndarray:
        """World (x, z) of every set cell of a channel, shape (N, 2); empty if no such channel."""
        idx = self.channels.get(channel)
        if idx is None:
            return np.zeros((0, 2))
        rows, cols = np.nonzero(self.grid[idx])
        x, z = self.cell_xz(rows, cols)
        return np.stack([x, z], axis=1)


@dataclass
class Navigator:
    clearance: float = 0.15
    wall_margin: float = 0.5
    reach: float = 1.35
    min_reach: float = 0.3
    half_fov: float = 30.0
    bumped: set[tuple[int, int]] = field(default_factory=set)
    traversed: set[tuple[int, int]] = field(default_factory=set)  # stood on: known reachable
    unknown_cost: float = 1.4  # a move onto a point never stood on costs this much (known ways are preferred)
    blocked: set[tuple[int, int]] = field(default_factory=set)
    bounds: tuple[int, int, int, int] = (0, 0, 0, 0)  # i_min, i_max, j_min, j_max

    def update(self, view: MapView, pose: Pose) -> None:
        """Recompute the blocked lattice points from the map's obstacle channel."""
        obs = view.points("obstacle")
        explored = view.points("explored")
        here = lattice_of(pose)
        pts = np.concatenate([explored, obs]) if len(obs) else explored
        if len(pts):
            i_lo, j_lo = np.floor(pts.min(axis=0) / GRID).astype(int) - 1
            i_hi, j_hi = np.ceil(pts.max(axis=0) / GRID).astype(int) + 1
        else:
            i_lo, j_lo, i_hi, j_hi = here[0] - 8, here[1] - 8, here[0] + 8, here[1] + 8
        self.bounds = (min(i_lo, here[0] - 2), max(i_hi, here[0] + 2), min(j_lo, here[1] - 2), max(j_hi, here[1] + 2))
        blocked: set[tuple[int, int]] = set()
        if len(obs):
            from scipy.spatial import cKDTree

            ii, jj = np.meshgrid(np.arange(self.bounds[0], self.bounds[1] + 1),
                                 np.arange(self.bounds[2], self.bounds[3] + 1), indexing="ij")
            lattice = np.stack([ii.ravel(), jj.ravel()], axis=1)
            d, _ = cKDTree(obs).query(lattice * GRID, k=1, distance_upper_bound=self.clearance)
            near_wall = np.zeros(len(lattice), bool)
            if self.wall_margin > 0:  # the room's walls bound the obstacle cells; keep off them
                lo, hi = obs.min(axis=0), obs.max(axis=0)
                xz = lattice * GRID
                near_wall = np.any((xz - lo < self.wall_margin) | (hi - xz < self.wall_margin), axis=1)
            blocked = {(int(i), int(j)) for i, j in lattice[np.isfinite(d) | near_wall]}
        blocked.discard(here)
        self.traversed.add(here)
        self.blocked = blocked

    def free(self, p: tuple[int, int]) -> bool:
        if p in self.traversed:
            return True
        i_lo, i_hi, j_lo, j_hi = self.bounds
        if not (i_lo <= p[0] <= i_hi and j_lo <= p[1] <= j_hi):
            return False
        return p not in self.blocked and p not in self.bumped

    def plan(self, pose: Pose, is_goal, max_expand: int = 60000) -> list[str] | None:
        """Actions from `pose` to the cheapest state where `is_goal(i, j, h)`; None if none is reachable."""
        start = (*lattice_of(pose), heading_of(pose.rotation))
        dist = {start: 0}
        prev: dict[tuple[int, int, int], tuple[tuple[int, int, int], str]] = {}
        heap = [(0, start)]
        expanded = 0
        while heap:
            d, s = heapq.heappop(heap)
            if d > dist.get(s, 1 << 30):
                continue
            if is_goal(*s):
                actions = []
                while s in prev:
                    s, a = prev[s]
                    actions.append(a)
                return actions[::-1]
            expanded += 1
            if expanded > max_expand:
                return None
            i, j, h = s
            di, dj = HEADINGS[h]
            nexts = [((i, j, (h + 1) % 4), "RotateRight"), ((i, j, (h - 1) % 4), "RotateLeft")]
            ahead = (i + di, j + dj)
            if self.free(ahead):
                nexts.append(((*ahead, h), "MoveAhead"))
            for n, a in nexts:
                cost = d + (self.unknown_cost if a == "MoveAhead" and (n[0], n[1]) not in self.traversed else 1)
                if cost < dist.get(n, 1 << 30):
                    dist[n] = cost
                    prev[n] = (s, a)
                    heapq.heappush(heap, (cost, n))
        return None

    def feel_out(self, pose: Pose, pocket: int = 4) -> list[str] | None:
        """When the map boxes the agent in (at most `pocket` free lattice points can be walked to from
        here), the turns and the MoveAhead that try the nearest side not bumped into, stood on or in the
        pocket: the map's clearances around nominal furniture boxes are guesses and the simulator's
        MoveAhead is the truth; a failed try is remembered as a bump. None when not boxed in, or when
        every side has been tried."""
        here = lattice_of(pose)
        pocket_points, todo = {here}, [here]
        while todo:
            i, j = todo.pop()
            for di, dj in HEADINGS:
                q = (i + di, j + dj)
                if q not in pocket_points and self.free(q):
                    pocket_points.add(q)
                    todo.append(q)
                    if len(pocket_points) > pocket:
                        return None
        h = heading_of(pose.rotation)
        for turn, actions in ((0, []), (1, ["RotateRight"]), (3, ["RotateLeft"]), (2, ["RotateRight", "RotateRight"])):
            di, dj = HEADINGS[(h + turn) % 4]
            q = (here[0] + di, here[1] + dj)
            if q not in self.bumped and q not in self.traversed and q not in pocket_points:
                return [*actions, "MoveAhead"]
        return None

    def sees(self, targets: np.ndarray, *, reach: float | None = None, slack: float = 0.0):
        """A goal test: position within `reach` of some target (x, z) point, inside the heading's view
        (`slack` widens the view, for targets nothing strict can see)."""
        reach, half_fov = (reach or self.reach) + slack, self.half_fov + 20 * slack
        if len(targets) > 400:
            targets = targets[np.linspace(0, len(targets) - 1, 400).astype(int)]
        cache: dict[tuple[int, int, int], bool] = {}
        cos_fov = math.cos(math.radians(half_fov))

        def is_goal(i: int, j: int, h: int) -> bool:
            key = (i, j, h)
            if key not in cache:
                v = targets - np.array([i * GRID, j * GRID])
                d = np.hypot(v[:, 0], v[:, 1])
                di, dj = HEADINGS[h]
                cos = (v[:, 0] * di + v[:, 1] * dj) / np.maximum(d, 1e-6)
                cache[key] = bool(np.any((d <= reach) & (d >= self.min_reach) & (cos >= cos_fov)))
            return cache[key]

        return is_goal

    def frontier_goal(self, view: MapView, pose: Pose, visited: set[tuple[int, int]], spacing: int = 4):
        """A goal test for exploration: a free lattice point, `spacing` points (1 m) or more from every
        point already looked around at, whose 1 m square is mostly unexplored; None when none remains."""
        far = _far_from(visited, spacing)
        idx = view.channels["explored"]
        explored = view.grid[idx]
        i_lo, i_hi, j_lo, j_hi = self.bounds
        best: set[tuple[int, int]] = set()
        half = view.size / 2
        k = int(round(0.5 / view.resolution))
        for i in range(i_lo + 1, i_hi):
            for j in range(j_lo + 1, j_hi):
                if not self.free((i, j)) or not far((i, j)):
                    continue
                c = int((i * GRID - view.origin[0]) / view.resolution + half)
                r = int((j * GRID - view.origin[1]) / view.resolution + half)
                if not (k <= r < view.size - k and k <= c < view.size - k):
                    continue
                window = explored[r - k:r + k, c - k:c + k]
                if window.mean() < 0.35:
                    best.add((i, j))
        if not best:
            return None
        return lambda i, j, h: (i, j) in best

    def coverage_goal(self, visited: set[tuple[int, int]], spacing: int = 6):
        """A goal test for covering the room once the frontiers are gone: a free lattice point at least
        `spacing` points (1.5 m) from every point looked around at; None when every free point is near one."""
        i_lo, i_hi, j_lo, j_hi = self.bounds
        far = _far_from(visited, spacing)
        goals = {(i, j) for i in range(i_lo + 1, i_hi) for j in range(j_lo + 1, j_hi)
                 if self.free((i, j)) and (i, j) not in self.bumped and far((i, j))}
        if not goals:
            return None
        return lambda i, j, h: (i, j) in goals


def _far_from(points: set[tuple[int, int]], spacing: int):
    """A test: is a lattice point `spacing` or more points (Chebyshev) from every one of `points`?"""
    seen = np.array(sorted(points)) if points else np.zeros((0, 2), int)

    def far(p: tuple[int, int]) -> bool:
        return not len(seen) or int(np.abs(seen - p).max(axis=1).min()) >= spacing

    return far


def horizon_for(pose: Pose, target: tuple[float, float, float]) -> int:
    """The horizon (a multiple of 15 in [-30, 60]) that centres `target` vertically."""
    d = math.hypot(target[0] - pose.x, target[2] - pose.z)
    down = math.degrees(math.atan2(pose.camera_height - target[1], max(d, 0.05)))
    return int(max(-30, min(60, 15 * round(down / 15))))
