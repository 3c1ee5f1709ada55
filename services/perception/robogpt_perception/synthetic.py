"""Synthetic frames: a tiny ray-caster of axis-aligned boxes on the floor (via geometry.pixel_rays).

It gives exact planar depth and instance ids, so the tests check the map against known geometry
and bench/perception_map.py times the update on realistic 300 x 300 frames. Not a simulator.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from robogpt_shared import geometry as g

FLOOR_ID = 1


@dataclass(frozen=True)
class Box:
    instance: int
    object_type: str
    lo: tuple[float, float, float]  # (x, y, z) min corner
    hi: tuple[float, float, float]  # (x, y, z) max corner


def render(pose: g.Pose, boxes: list[Box], camera: g.Camera = g.DEFAULT_CAMERA,
           floor: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """(depth (H, W) float32, instance ids (H, W) int32); the floor y = 0 has id FLOOR_ID."""
    origin, dirs = g.pixel_rays(pose, camera)
    depth = np.full(dirs.shape[:2], np.inf)
    ids = np.zeros(dirs.shape[:2], dtype=np.int32)
    if floor:
        with np.errstate(divide="ignore", invalid="ignore"):
            t = -origin[1] / dirs[..., 1]
        hit = (dirs[..., 1] < 0) & (t > 0)
        depth[hit] = t[hit]
        ids[hit] = FLOOR_ID
    for box in boxes:
        lo, hi = np.array(box.lo), np.array(box.hi)
        with np.errstate(divide="ignore", invalid="ignore"):
            t1 = (lo - origin) / dirs
            t2 = (hi - origin) / dirs
        tmin = np.nanmax(np.minimum(t1, t2), axis=-1)
        tmax = np.nanmin(np.maximum(t1, t2), axis=-1)
        hit = (tmax >= tmin) & (tmin > 0) & (tmin < depth)
        depth[hit] = tmin[hit]
        ids[hit] = box.instance
    depth[~np.isfinite(depth)] = 0.0
    return depth.astype(np.float32), ids


def rgb_of(ids: np.ndarray) -> np.ndarray:
    rng = np.random.default_rng(7)
    palette = rng.integers(0, 256, (int(ids.max()) + 1, 3), dtype=np.uint8)
    return palette[ids]


def frame_payload(pose: g.Pose, boxes: list[Box], step: int, camera: g.Camera = g.DEFAULT_CAMERA) -> dict:
    """A POST /episodes/{id}/frames body for this scene."""
    depth, ids = render(pose, boxes, camera)
    return {
        "rgb": g.encode_rgb(rgb_of(ids)),
        "depth": g.encode_depth(depth),
        "segmentation": g.encode_segmentation(ids),
        "instances": [{"id": FLOOR_ID, "object_type": "Floor"}]
        + [{"id": b.instance, "object_type": b.object_type, "object_id": f"{b.object_type}|{b.instance}"} for b in boxes],
        "pose": pose.model_dump(),
        "step": step,
        "width": camera.width,
        "height": camera.height,
    }

