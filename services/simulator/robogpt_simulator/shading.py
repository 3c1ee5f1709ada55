"""The textured appearance's colour pass: one vectorised pass over the frame after the ray cast.

The ray cast (render.py) leaves, per pixel, the planar depth and the surface hit (0 the room, then
the wall blocks, then the drawn objects). From them: the hit point; the box face it lies on (the
axis along which the point is nearest its box's boundary) and so the face code
2 * axis + (ray positive along it), whose normal faces the camera, outside faces and an open
container's inner walls alike; the texel of the surface's material at the two in-face coordinates,
lit for that face code (Look.lit: light, Lambert, exposure); then the vignette and the sensor noise.
The room's faces take the floor, wall or ceiling material by face code.
"""

from __future__ import annotations

import zlib

import numpy as np
from robogpt_shared.geometry import Camera, Pose

from robogpt_simulator.appearance import (
    NOISE_PAD,
    ROOM_CEILING,
    ROOM_FLOOR,
    ROOM_WALL,
    TILE,
    WRAP,
    Look,
    unit_noise,
)
from robogpt_simulator.world import SimObject

_MASK = TILE - 1


def material_table(look: Look, drawn: list[SimObject], n_blocks: int) -> np.ndarray:
    """(surfaces * 6,) material row per surface and face code (surface-major)."""
    wall, floor, ceiling = look.material(ROOM_WALL), look.material(ROOM_FLOOR), look.material(ROOM_CEILING)
    rows = [[wall, wall, floor, ceiling, wall, wall]] + [[wall] * 6] * n_blocks
    for o in drawn:
        m = look.material(look.material_key(o.object_id, o.object_type, o.fixed), o.object_type)
        rows.append([m] * 6)
    return np.array(rows, dtype=np.int32).ravel()


def face_codes(pose: Pose, dirs: np.ndarray, positive: tuple, depth: np.ndarray, surf: np.ndarray,
               boxes: list) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Face code (H, W) int32 of every pixel's hit, and its two in-face coordinates (u, v) in metres."""
    lo = np.array([b[0] for b in boxes], dtype=np.float32)
    hi = np.array([b[1] for b in boxes], dtype=np.float32)
    centre, half = (lo + hi) / 2, (hi - lo) / 2
    origin = (pose.x, pose.camera_height, pose.z)
    p = [np.float32(origin[a]) + depth * dirs[..., a] for a in range(3)]
    # distance to the box boundary along each axis (0 on a face of that axis)
    d = [np.take(half[:, a], surf) - np.abs(p[a] - np.take(centre[:, a], surf)) for a in range(3)]
    on_x = (d[0] <= d[1]) & (d[0] <= d[2])
    on_y = ~on_x & (d[1] <= d[2])
    code = np.where(on_x, positive[0], np.where(on_y, positive[1] + 2, positive[2] + 4)).astype(np.int32)
    return code, np.where(on_x, p[2], p[0]), np.where(on_y, p[2], p[1])


def vignette(look: Look, h: int, w: int) -> np.ndarray:
    """(h, w, 1) float32 gain: 1 at the centre, 1 - look.vignette in the corners."""
    v = look.vignettes.get((h, w))
    if v is None:
        yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
        r2 = ((yy + 0.5 - h / 2) / (h / 2)) ** 2 + ((xx + 0.5 - w / 2) / (w / 2)) ** 2
        v = look.vignettes[(h, w)] = (1.0 - look.vignette * r2 / 2.0).astype(np.float32)[..., None]
    return v


def shade_frame(look: Look, pose: Pose, camera: Camera, dirs: np.ndarray, positive: tuple, depth: np.ndarray,
                surf: np.ndarray, boxes: list, drawn: list[SimObject], n_blocks: int) -> np.ndarray:
    """RGB uint8 (H, W, 3) of the textured look; `dirs` the camera's ray directions (unit planar depth),
    `positive` per axis whether the ray goes up that axis, `boxes` the (lo, hi) of every surface."""
    h, w = camera.height, camera.width
    table = material_table(look, drawn, n_blocks)
    code, u, v = face_codes(pose, dirs, positive, depth, surf, boxes)
    mat = np.take(table, surf * 6 + code)
    scale = np.take(look.scales, mat)
    iu = (u * scale + WRAP).astype(np.int32) & _MASK
    iv = (v * scale + WRAP).astype(np.int32) & _MASK
    packed = np.take(look.lit, ((mat * 6 + code) * TILE + iv) * TILE + iu)
    lit = packed.view(np.uint8).reshape(h, w, 4)[..., :3]
    k = zlib.crc32(f"{look.seed},{pose.x:.3f},{pose.z:.3f},{pose.rotation},{pose.horizon}".encode())
    dy, dx = k % NOISE_PAD, (k >> 8) % NOISE_PAD  # the noise differs between poses, not between renders of one
    out = lit * vignette(look, h, w)
    out += unit_noise(h, w)[dy:dy + h, dx:dx + w] * np.float32(look.noise_sigma)
    np.clip(out, 0.0, 255.0, out=out)
    return out.astype(np.uint8)
