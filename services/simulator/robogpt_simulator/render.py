"""Egocentric RGB, planar depth (metres) and instance segmentation, ray-cast against the scene's boxes.

Camera: robogpt_shared.geometry (ideal pinhole, 60 degrees horizontal FOV, 300 x 300 by default,
eye `camera_height` above the floor, yaw 0 = +z, horizon positive = looking down). The room is the
floor plan's reachable area grown by ROOM_MARGIN, 2.6 m high; every object is its axis-aligned box
(geometry3d) in a colour fixed by its type, its top face brighter than its sides. Objects inside closed
containers are not drawn; an open container is drawn by its inner far walls, so what it holds shows. Pixel depth is the ray's planar depth, so unproject(depth) gives back the
hit points. Segmentation: 0 = room (floor, walls), i > 0 = the i-th drawn object (`ids` maps them).

Appearance (appearance.py): flat, the colours above (the default), or textured, where the cast records
the surface each pixel hits and shading.py colours the frame from a seeded look (materials, light,
camera); the mode changes RGB only.
"""

from __future__ import annotations

import zlib
from functools import lru_cache

import numpy as np
from robogpt_shared.geometry import DEFAULT_CAMERA, Camera, Pose, camera_position, camera_rotation, pixel_rays

from robogpt_simulator.appearance import FLAT, Appearance, look_for
from robogpt_simulator.shading import shade_frame
from robogpt_simulator.walls import wall_blocks
from robogpt_simulator.world import CONTAINERS, World

ROOM_MARGIN = 0.6
ROOM_HEIGHT = 2.6
NEAR = 0.05


def type_colour(obj_type: str) -> np.ndarray:
    h = zlib.crc32(obj_type.encode())
    return np.array([60 + h % 180, 60 + (h >> 8) % 180, 60 + (h >> 16) % 180], dtype=np.float64)


@lru_cache(maxsize=64)
def _inverse_dirs(rotation: float, horizon: float, width: int, height: int, hfov: float):
    """Per-axis inverse ray directions (they depend on the camera's orientation only)."""
    _, dirs = pixel_rays(Pose(x=0.0, z=0.0, rotation=rotation, horizon=horizon), Camera(width, height, hfov))
    with np.errstate(divide="ignore"):
        inv = (1.0 / dirs).astype(np.float32)
    positive = tuple((inv[..., a] > 0).astype(np.float32) for a in range(3))
    return dirs.astype(np.float32), inv[..., 0].copy(), inv[..., 1].copy(), inv[..., 2].copy(), positive


def _enter_exit(origin, inv, lo, hi, rows: slice, cols: slice):
    """Ray parameters where each pixel's ray enters and leaves the box [lo, hi] (slab method)."""
    t_in = t_out = None
    for axis in range(3):
        i = inv[axis][rows, cols]
        with np.errstate(invalid="ignore"):  # python floats keep the float32 arrays float32
            a = float(lo[axis] - origin[axis]) * i
            b = float(hi[axis] - origin[axis]) * i
        near, far = np.minimum(a, b), np.maximum(a, b)
        t_in = near if t_in is None else np.maximum(t_in, near)
        t_out = far if t_out is None else np.minimum(t_out, far)
    return t_in, t_out


_EDGES = np.array([(i, j) for i in range(8) for j in range(i + 1, 8) if (i ^ j).bit_count() == 1])


def _pixel_rects(corners: np.ndarray, pose, camera: Camera) -> list[tuple[int, int, int, int] | None]:
    """Image rectangle (rows, cols) covering each box's projection, with the box clipped to the near
    plane (corners in front, plus where its 12 edges cross the plane); None when wholly behind."""
    cam = (corners - camera_position(pose)) @ camera_rotation(pose)  # (N, 8, 3) camera coordinates
    z = cam[..., 2]
    a, b = cam[:, _EDGES[:, 0]], cam[:, _EDGES[:, 1]]  # (N, 12, 3)
    za, zb = a[..., 2], b[..., 2]
    crossing = (za - NEAR) * (zb - NEAR) < 0
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(crossing, (NEAR - za) / (zb - za), 0.0)
    cut = a + (b - a) * t[..., None]  # (N, 12, 3), valid where crossing
    pts = np.concatenate([cam, cut], axis=1)
    valid = np.concatenate([z > NEAR, crossing], axis=1)
    zz = np.where(valid, np.maximum(pts[..., 2], NEAR), 1.0)
    u = camera.fx * pts[..., 0] / zz + camera.cx
    v = camera.fy * pts[..., 1] / zz + camera.cy
    big = 1e9
    u0 = np.where(valid, u, big).min(axis=1)
    u1 = np.where(valid, u, -big).max(axis=1)
    v0 = np.where(valid, v, big).min(axis=1)
    v1 = np.where(valid, v, -big).max(axis=1)
    out: list[tuple[int, int, int, int] | None] = []
    for k in range(len(corners)):
        if not valid[k].any():
            out.append(None)
            continue
        r0, r1 = max(int(np.floor(v0[k])), 0), min(int(np.ceil(v1[k])) + 1, camera.height)
        c0, c1 = max(int(np.floor(u0[k])), 0), min(int(np.ceil(u1[k])) + 1, camera.width)
        out.append((r0, r1, c0, c1) if r0 < r1 and c0 < c1 else None)
    return out


_ROOM_PALETTE = np.array([[164, 160, 152], [140, 115, 90], [235, 235, 235], [205, 200, 190]], dtype=np.uint8)
_CORNERS = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], dtype=np.float64)


def _draw_walls(world: World, origin, inv, pose, camera: Camera, depth: np.ndarray, rgb: np.ndarray | None,
                surf: np.ndarray | None = None) -> list:
    """The floor plan's wall blocks (robogpt_simulator.walls), in the walls' colour (or, textured,
    surface 1 + k in `surf`); segmentation 0. Returns the blocks."""
    blocks = wall_blocks(world, ROOM_HEIGHT)
    if not blocks:
        return blocks
    lo_all = np.array([b[0] for b in blocks])
    hi_all = np.array([b[1] for b in blocks])
    corners = lo_all[:, None, :] + (hi_all - lo_all)[:, None, :] * _CORNERS[None]
    for k, (lo, hi, rect) in enumerate(zip(lo_all, hi_all, _pixel_rects(corners, pose, camera))):
        if rect is None:
            continue
        r0, r1, c0, c1 = rect
        t_in, t_out = _enter_exit(origin, inv, lo, hi, slice(r0, r1), slice(c0, c1))
        region = depth[r0:r1, c0:c1]
        mask = (t_out >= t_in) & (t_in > NEAR) & (t_in < region)
        if mask.any():
            region[mask] = t_in[mask]
            if surf is None:
                rgb[r0:r1, c0:c1][mask] = _ROOM_PALETTE[0]
            else:
                surf[r0:r1, c0:c1][mask] = 1 + k
    return blocks


def render_frames(world: World, camera: Camera = DEFAULT_CAMERA, appearance: Appearance = FLAT):
    """(rgb uint8 HxWx3, depth float32 HxW, segmentation int32 HxW, {instance: objectId}).

    `appearance` changes the RGB only: depth, segmentation and ids are the same in every mode."""
    textured = appearance.mode == "textured"
    pose = world.agent.pose()
    origin = camera_position(pose).astype(np.float32)
    cached = _inverse_dirs(pose.rotation, pose.horizon, camera.width, camera.height, camera.hfov_deg)
    inv, pos = cached[1:4], cached[4]
    h, w = camera.height, camera.width
    x0, x1, z0, z1 = world.floor_plan.bounds
    room_lo = (x0 - ROOM_MARGIN, 0.0, z0 - ROOM_MARGIN)
    room_hi = (x1 + ROOM_MARGIN, ROOM_HEIGHT, z1 + ROOM_MARGIN)
    # the eye is inside the room: each ray leaves it through the nearest of its three facing planes
    tx, ty, tz = (inv[a] * (float(room_lo[a] - origin[a]) + pos[a] * float(room_hi[a] - room_lo[a])) for a in range(3))
    depth = np.minimum(np.minimum(tx, ty), tz)
    if textured:
        rgb = None
        surf = np.zeros((h, w), dtype=np.int32)  # 0 room, 1 + k wall block k, then the drawn objects
    else:
        code = np.full((h, w), 3, dtype=np.uint8)  # 0 x-wall, 1 floor, 2 ceiling, 3 z-wall
        code[depth == tx] = 0
        code[(depth == ty) & (inv[1] < 0)] = 1
        code[(depth == ty) & (inv[1] > 0)] = 2
        rgb = _ROOM_PALETTE[code]
        surf = None
    seg = np.zeros((h, w), dtype=np.int32)
    ids: dict[int, str] = {}
    blocks = _draw_walls(world, origin, inv, pose, camera, depth, rgb, surf)
    objs = [o for o in world.live() if not world.enclosed(o)]
    drawn = []
    if objs:
        lo_all = np.array([o.box.lo for o in objs])
        hi_all = np.array([o.box.hi for o in objs])
        corners = lo_all[:, None, :] + (hi_all - lo_all)[:, None, :] * _CORNERS[None]
        for obj, lo, hi, rect in zip(objs, lo_all, hi_all, _pixel_rects(corners, pose, camera)):
            if rect is None:
                continue
            r0, r1, c0, c1 = rect
            t_in, t_out = _enter_exit(origin, inv, lo, hi, slice(r0, r1), slice(c0, c1))
            region = depth[r0:r1, c0:c1]
            if obj.is_open and obj.object_type in CONTAINERS:
                t_in = t_out  # an open container shows its inside: the ray stops at the far wall
            mask = (t_out >= t_in) & (t_in > NEAR) & (t_in < region)
            if not mask.any():
                continue
            drawn.append(obj)
            n = len(drawn)
            ids[n] = obj.object_id
            t_hit = t_in[mask]
            region[mask] = t_hit
            seg[r0:r1, c0:c1][mask] = n
            if textured:
                surf[r0:r1, c0:c1][mask] = 1 + len(blocks) + n - 1
                continue
            y_hit = float(origin[1]) + t_hit / inv[1][r0:r1, c0:c1][mask]
            colour = type_colour(obj.object_type)
            shaded = np.where((np.abs(y_hit - float(hi[1])) < 2e-3)[:, None], colour, colour * 0.75)
            rgb[r0:r1, c0:c1][mask] = shaded.astype(np.uint8)
    if textured:
        look = look_for(appearance.seed, world.floor_plan.name)
        boxes = [(room_lo, room_hi), *blocks, *((o.box.lo, o.box.hi) for o in drawn)]
        rgb = shade_frame(look, pose, camera, cached[0], pos, depth, surf, boxes, drawn, len(blocks))
    return rgb, depth.astype(np.float32), seg, ids
