"""The map as a picture (opencv): explored floor, obstacles, object blobs, the path and the agent.

North-up: +z points up the image, +x to the right. The picture is cropped to the explored area
(with a margin) and scaled up so a cell is at least a few pixels.
"""

from __future__ import annotations

import hashlib
import math

import cv2
import numpy as np
from robogpt_shared.geometry import Pose

from robogpt_perception.semantic_map import N_BASE, SemanticMap

FREE = (235, 235, 235)
UNEXPLORED = (255, 255, 255)
OBSTACLE = (90, 90, 90)
PATH = (200, 120, 0)
AGENT = (0, 0, 220)
MARGIN_CELLS = 10
MIN_SIDE_PX = 480


def colour_of(name: str) -> tuple[int, int, int]:
    """A stable, saturated BGR colour per object type."""
    h = int(hashlib.sha1(name.encode()).hexdigest()[:4], 16) % 180
    hsv = np.array([[[h, 200, 220]]], dtype=np.uint8)
    return tuple(int(c) for c in cv2.cvtColor(hsv, cv2.COLOR_HSV2BGR)[0, 0])


def render_png(smap: SemanticMap, agent: Pose | None, path: list[tuple[float, float]]) -> bytes:
    grid = smap.grid
    m = smap.params.size
    image = np.full((m, m, 3), UNEXPLORED, dtype=np.uint8)
    image[grid[1]] = FREE
    image[grid[0]] = OBSTACLE
    for k, name in enumerate(smap.channels[N_BASE:], start=N_BASE):
        image[grid[k]] = colour_of(name)
    rows, cols = np.nonzero(grid[1])
    points = [smap.cell_of(x, z) for x, z in path]
    cells = [p for p in points if p is not None]
    if rows.size or cells:
        all_r = np.concatenate([rows, [c[0] for c in cells]]).astype(int)
        all_c = np.concatenate([cols, [c[1] for c in cells]]).astype(int)
        r0, r1 = max(all_r.min() - MARGIN_CELLS, 0), min(all_r.max() + MARGIN_CELLS + 1, m)
        c0, c1 = max(all_c.min() - MARGIN_CELLS, 0), min(all_c.max() + MARGIN_CELLS + 1, m)
    else:
        r0, r1, c0, c1 = 0, m, 0, m
    scale = max(1, math.ceil(MIN_SIDE_PX / max(r1 - r0, c1 - c0)))
    crop = cv2.resize(image[r0:r1, c0:c1], None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)

    def px(cell: tuple[int, int]) -> tuple[int, int]:
        return (int((cell[1] - c0 + 0.5) * scale), int((cell[0] - r0 + 0.5) * scale))

    if len(cells) >= 2:
        cv2.polylines(crop, [np.array([px(c) for c in cells], dtype=np.int32)], False, PATH, max(1, scale // 2))
    if agent is not None and (cell := smap.cell_of(agent.x, agent.z)) is not None:
        start = px(cell)
        length = 6 * scale
        yaw = math.radians(agent.rotation)
        end = (int(start[0] + length * math.sin(yaw)), int(start[1] + length * math.cos(yaw)))
        cv2.circle(crop, start, max(2, scale), AGENT, -1)
        cv2.arrowedLine(crop, start, end, AGENT, max(1, scale // 2), tipLength=0.35)
    ok, buf = cv2.imencode(".png", cv2.flip(crop, 0))  # rows grow with +z: flip so +z is up
    if not ok:
        raise RuntimeError("PNG encoding failed")
    return buf.tobytes()
