"""What the agent sees: AI2-THOR's `visible` (in the frame and within 1.5 m), on our boxes.

An object is visible when some sample point of its box (a 3 x 3 x 3 grid plus the box point nearest
the camera) projects inside the frame in front of the camera and lies within VISIBILITY_DISTANCE of
the agent's vertical axis, and no closed container encloses it. AI2-THOR 2.1 gathers candidates with
a vertical capsule of that radius around the agent, so the distance is horizontal: an object on the
floor 1.4 m away is in reach although the eye is 2 m from it. The held object is not listed (ALFRED ignores it
when matching masks). Occlusion between objects is not modelled: AI2-THOR ray-casts, we do not.
"""

from __future__ import annotations

import numpy as np
from robogpt_shared.geometry import DEFAULT_CAMERA, Camera, camera_position, project

from robogpt_simulator.world import SimObject, World

VISIBILITY_DISTANCE = 1.5
_GRID = np.array([(i, j, k) for i in (0.0, 0.5, 1.0) for j in (0.0, 0.5, 1.0) for k in (0.0, 0.5, 1.0)])


def visibility(world: World, camera: Camera = DEFAULT_CAMERA) -> dict[str, tuple[bool, float]]:
    """objectId -> (visible, horizontal distance from the agent to the object's box) per live object."""
    objs = [o for o in world.live() if not world.is_held(o)]
    if not objs:
        return {}
    pose = world.agent.pose()
    cam = camera_position(pose)
    lo = np.array([o.box.lo for o in objs])
    hi = np.array([o.box.hi for o in objs])
    nearest = np.clip(cam, lo, hi)  # (N, 3)
    dist = np.linalg.norm((nearest - cam)[:, [0, 2]], axis=1)
    pts = lo[:, None, :] + (hi - lo)[:, None, :] * _GRID[None]  # (N, 27, 3)
    pts = np.concatenate([pts, nearest[:, None, :]], axis=1)
    uv, depth = project(pts, pose, camera)
    in_view = (depth > 1e-6) & (uv[..., 0] >= 0) & (uv[..., 0] <= camera.width) & (uv[..., 1] >= 0) & (uv[..., 1] <= camera.height)
    close = np.linalg.norm((pts - cam)[..., [0, 2]], axis=2) <= VISIBILITY_DISTANCE
    seen = np.any(in_view & close, axis=1)
    out: dict[str, tuple[bool, float]] = {}
    for o, s, d in zip(objs, seen.tolist(), dist.tolist()):
        out[o.object_id] = (bool(s) and not world.enclosed(o), float(d))
    return out


def is_visible(world: World, obj: SimObject, camera: Camera = DEFAULT_CAMERA) -> bool:
    return visibility(world, camera).get(obj.object_id, (False, 0.0))[0]
