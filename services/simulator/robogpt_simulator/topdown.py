"""A top-down PNG of a scene: reachable cells, object boxes (fixed dark, movable by type colour),
the agent as a triangle pointing where it faces. 40 pixels per metre; +x right, +z up."""

from __future__ import annotations

import math

import cv2
import numpy as np

from robogpt_simulator.render import type_colour
from robogpt_simulator.scene import GRID
from robogpt_simulator.walls import wall_blocks
from robogpt_simulator.world import World

PX_PER_M = 40
MARGIN = 1.0


def topdown_image(world: World) -> np.ndarray:
    x0, x1, z0, z1 = world.floor_plan.bounds
    x0, z0, x1, z1 = x0 - MARGIN, z0 - MARGIN, x1 + MARGIN, z1 + MARGIN
    w, h = int((x1 - x0) * PX_PER_M), int((z1 - z0) * PX_PER_M)

    def px(x: float, z: float) -> tuple[int, int]:
        return int((x - x0) * PX_PER_M), int((z1 - z) * PX_PER_M)

    img = np.full((h, w, 3), 255, dtype=np.uint8)
    half = GRID / 2
    for cx, cz in world.floor_plan.reachable | world.extra_cells:
        cv2.rectangle(img, px(cx * GRID - half, cz * GRID + half), px(cx * GRID + half, cz * GRID - half), (225, 225, 225), -1)
    for lo, hi in wall_blocks(world, 1.0):
        cv2.rectangle(img, px(lo[0], hi[2]), px(hi[0], lo[2]), (150, 150, 150), -1)
    for o in sorted(world.live(), key=lambda o: (not o.fixed, o.box.lo[1])):
        colour = (90, 90, 90) if o.fixed else tuple(int(c) for c in type_colour(o.object_type))
        cv2.rectangle(img, px(o.box.lo[0], o.box.hi[2]), px(o.box.hi[0], o.box.lo[2]), colour, -1 if not o.fixed else 1)
    a = world.agent
    yaw = math.radians(a.rotation)
    tip = (a.x + 0.3 * math.sin(yaw), a.z + 0.3 * math.cos(yaw))
    left = (a.x + 0.12 * math.sin(yaw - 2.3), a.z + 0.12 * math.cos(yaw - 2.3))
    right = (a.x + 0.12 * math.sin(yaw + 2.3), a.z + 0.12 * math.cos(yaw + 2.3))
    cv2.fillPoly(img, [np.array([px(*tip), px(*left), px(*right)], dtype=np.int32)], (220, 30, 30))
    return img


def topdown_png(world: World) -> bytes:
    ok, buf = cv2.imencode(".png", topdown_image(world)[..., ::-1])
    if not ok:
        raise ValueError("PNG encoding failed")
    return buf.tobytes()
