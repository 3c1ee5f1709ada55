"""The global semantic map of the RoboGPT paper: a (2 + C) x M x M binary grid of square cells.

Channel 0 is `obstacle` (depth points between `obstacle_min_height` and `obstacle_max_height`
above the floor), channel 1 `explored` (every cell a depth point fell in), then one channel per
object type. Cell (row, col) covers world x in [ox + (col - M/2) * res, + res) and z in
[oz + (row - M/2) * res, + res): rows follow +z, columns +x, (ox, oz) is the map centre.

Each frame is unprojected with `robogpt_shared.geometry`, binned into cells and OR-ed into the
grid. The paper's dynamic update: an object blob (8-connected cells of one channel) of which at
least `refresh_min_visible` is in view this frame, with no pixel of its type landing within
`refresh_radius_cells` of it, is cleared — the target is not where the map put it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np
from robogpt_shared.geometry import Camera, Pose, unproject

N_BASE = 2  # obstacle, explored


@dataclass(frozen=True)
class MapParams:
    resolution: float = 0.05
    size: int = 480
    max_depth: float = 5.0
    obstacle_min_height: float = 0.15
    obstacle_max_height: float = 1.8
    refresh_radius_cells: int = 2
    refresh_min_visible: float = 0.5


@dataclass(frozen=True)
class Observation:
    """What a backend makes of a frame: planar depth (0 = no reading) and instance segmentation."""

    depth: np.ndarray  # (H, W) float, metres
    instance_ids: np.ndarray  # (H, W) int, 0 = nothing
    instance_types: dict[int, str]  # id -> ontology type (ids of non-objects are absent)
    instance_object_ids: dict[int, str | None] = field(default_factory=dict)
    camera: Camera = field(default_factory=Camera)


@dataclass(frozen=True)
class SeenInstance:
    instance: int
    object_type: str
    object_id: str | None
    pixels: int
    centroid: tuple[float, float, float] | None
    cell: tuple[int, int] | None
    mapped: bool


@dataclass(frozen=True)
class FrameUpdate:
    instances: list[SeenInstance]
    type_pixels: dict[str, int]  # pixels per ontology type in this frame
    cleared: list[str]  # channels whose stale blobs were removed


class SemanticMap:
    def __init__(self, channels: list[str], params: MapParams, origin: tuple[float, float],
                 grid: np.ndarray | None = None) -> None:
        self.channels = list(channels)
        self.params = params
        self.origin = (float(origin[0]), float(origin[1]))
        shape = (len(self.channels), params.size, params.size)
        self.grid = np.zeros(shape, dtype=bool) if grid is None else grid
        if self.grid.shape != shape or self.grid.dtype != bool:
            raise ValueError(f"grid {self.grid.shape}/{self.grid.dtype} does not match {shape}/bool")
        self._index = {name: i for i, name in enumerate(self.channels)}

    # --- cells <-> world -------------------------------------------------------------------
    def cells_of(self, x: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(row, col) of world points; the same binning `integrate` uses."""
        half = self.params.size // 2
        col = np.floor((np.asarray(x) - self.origin[0]) / self.params.resolution).astype(np.int64) + half
        row = np.floor((np.asarray(z) - self.origin[1]) / self.params.resolution).astype(np.int64) + half
        return row, col

    def cell_of(self, x: float, z: float) -> tuple[int, int] | None:
        row, col = self.cells_of(np.array([x]), np.array([z]))
        r, c = int(row[0]), int(col[0])
        return (r, c) if self.in_bounds(r, c) else None

    def in_bounds(self, row: int, col: int) -> bool:
        return 0 <= row < self.params.size and 0 <= col < self.params.size

    def world_of(self, row: float, col: float) -> tuple[float, float]:
        """World (x, z) of the centre of cell (row, col)."""
        half = self.params.size // 2
        res = self.params.resolution
        return (self.origin[0] + (col - half + 0.5) * res, self.origin[1] + (row - half + 0.5) * res)

    def channel(self, name: str) -> np.ndarray:
        return self.grid[self._index[name]]

    # --- the update -------------------------------------------------------------------------
    def integrate(self, obs: Observation, pose: Pose) -> FrameUpdate:
        p = self.params
        m = p.size
        points = unproject(np.asarray(obs.depth, dtype=np.float32), pose, obs.camera)
        inv = 1.0 / p.resolution
        with np.errstate(invalid="ignore"):
            col = (points[..., 0] - self.origin[0]) * inv + m // 2
            row = (points[..., 2] - self.origin[1]) * inv + m // 2
            # NaN (no reading) fails every comparison, so `ok` also drops missing depth
            ok = (np.asarray(obs.depth) <= p.max_depth) & (col >= 0) & (col < m) & (row >= 0) & (row < m)
        flat = row[ok].astype(np.int64) * m + col[ok].astype(np.int64)
        ids_all = np.asarray(obs.instance_ids)
        ids = ids_all[ok]

        observed = np.zeros(m * m, dtype=bool)
        observed[flat] = True
        observed = observed.reshape(m, m)
        self.grid[1] |= observed
        height = points[..., 1][ok]
        blocking = (height > p.obstacle_min_height) & (height < p.obstacle_max_height)
        self.grid[0].reshape(-1)[flat[blocking]] = True

        # per-pixel channel via a lookup table over instance ids
        max_id = int(ids_all.max(initial=0))
        lut = np.full(max_id + 1, -1, dtype=np.int64)
        for inst, typ in obs.instance_types.items():
            if inst <= max_id and typ in self._index:
                lut[inst] = self._index[typ]
        ch = lut[ids]
        in_frame = np.nonzero(np.bincount(ch + 1, minlength=len(self.channels) + 1)[1:])[0]
        seen = {int(c): flat[ch == c] for c in in_frame}
        cleared = self._refresh(observed, seen)
        flat_grid = self.grid.reshape(len(self.channels), -1)
        for c, cells in seen.items():
            flat_grid[c, cells] = True
        instances, type_pixels = self._summarise(obs, ids_all, ids, points, ok)
        return FrameUpdate(instances=instances, type_pixels=type_pixels, cleared=cleared)

    def _refresh(self, observed: np.ndarray, seen: dict[int, np.ndarray]) -> list[str]:
        """Clear blobs that are in view but not seen near where the map has them (dynamic update)."""
        p = self.params
        rows, cols = np.nonzero(observed.any(axis=1))[0], np.nonzero(observed.any(axis=0))[0]
        if rows.size == 0:
            return []
        margin = p.refresh_radius_cells + 8
        r0, r1 = max(rows[0] - margin, 0), min(rows[-1] + margin + 1, p.size)
        c0, c1 = max(cols[0] - margin, 0), min(cols[-1] + margin + 1, p.size)
        view = observed[r0:r1, c0:c1]
        window = self.grid[N_BASE:, r0:r1, c0:c1]
        present = np.nonzero(window.any(axis=(1, 2)))[0]
        kernel = np.ones((2 * p.refresh_radius_cells + 1,) * 2, dtype=np.uint8)
        cleared = []
        for k in present:
            c = int(k) + N_BASE
            blobs = window[k]
            n, labels = cv2.connectedComponents(blobs.view(np.uint8), connectivity=8)
            area = np.bincount(labels.ravel(), minlength=n)
            visible = np.bincount(labels[view], minlength=n)
            seen_here = np.zeros(view.shape, dtype=np.uint8)
            sr, sc = np.divmod(seen.get(c, np.zeros(0, dtype=np.int64)), p.size)
            seen_here[sr - r0, sc - c0] = 1  # seen cells are observed cells, so inside the window
            near = np.bincount(labels[cv2.dilate(seen_here, kernel) > 0], minlength=n)
            stale = (visible >= p.refresh_min_visible * area) & (near == 0)
            stale[0] = False  # label 0 is the background
            if stale.any():
                blobs[stale[labels]] = False
                cleared.append(self.channels[c])
        return cleared

    def _summarise(self, obs: Observation, ids_all: np.ndarray, ids: np.ndarray, points: np.ndarray,
                   ok: np.ndarray) -> tuple[list[SeenInstance], dict[str, int]]:
        n = int(ids_all.max(initial=0)) + 1
        pixels = np.bincount(ids_all.ravel(), minlength=n)
        counts = np.bincount(ids, minlength=n)
        sums = [np.bincount(ids, weights=points[..., a][ok], minlength=n) for a in range(3)]
        instances: list[SeenInstance] = []
        type_pixels: dict[str, int] = {}
        for inst, typ in sorted(obs.instance_types.items()):
            if inst >= n or pixels[inst] == 0:
                continue
            centroid = None
            cell = None
            if counts[inst] > 0:
                centroid = tuple(float(s[inst] / counts[inst]) for s in sums)
                cell = self.cell_of(centroid[0], centroid[2])
            instances.append(SeenInstance(
                instance=inst, object_type=typ, object_id=obs.instance_object_ids.get(inst),
                pixels=int(pixels[inst]), centroid=centroid, cell=cell, mapped=typ in self._index,
            ))
            type_pixels[typ] = type_pixels.get(typ, 0) + int(pixels[inst])
        return instances, type_pixels

    # --- reading -----------------------------------------------------------------------------
    def blobs(self, name: str) -> list[tuple[int, tuple[float, float], tuple[int, int]]]:
        """(cells, world centroid (x, z), the blob's cell nearest the centroid) of each 8-connected
        blob of a channel."""
        grid = self.channel(name)
        if not grid.any():
            return []
        n, labels, stats, centroids = cv2.connectedComponentsWithStats(grid.view(np.uint8), connectivity=8)
        rows, cols = np.nonzero(labels)
        owner = labels[rows, cols]
        out = []
        for k in range(1, n):
            cx, cy = centroids[k]
            mine = owner == k
            nearest = np.argmin((rows[mine] - cy) ** 2 + (cols[mine] - cx) ** 2)
            cell = (int(rows[mine][nearest]), int(cols[mine][nearest]))
            out.append((int(stats[k, cv2.CC_STAT_AREA]), self.world_of(cy, cx), cell))
        return out
