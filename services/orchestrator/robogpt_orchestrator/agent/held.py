"""The robot ignores what is in its own hand when it maps.

AI2-THOR (and our simulator) draws the held object in front of the camera. Mapped as it is, its
depth becomes an obstacle half a metre ahead wherever the agent walks, and its type a phantom
instance there, so a robot carrying a pillow walls itself in. As FILM and its successors do, the
pixels of the held object (and of what it carries) are dropped before the frame goes to the map:
depth 0 (no reading) and segmentation 0 (nothing).
"""

from __future__ import annotations

from robogpt_shared.contracts.perception import FrameRequest
from robogpt_shared.contracts.simulator import Observation
from robogpt_shared.geometry import decode_depth, decode_segmentation, encode_depth, encode_segmentation


def held_tree(observation: Observation) -> set[str]:
    """The held object's id and the ids of the objects inside or on it."""
    held = observation.held_object
    if held is None:
        return set()
    return {held} | {o.object_id for o in observation.visible_objects if o.parent_receptacle == held}


def without_held(frame: FrameRequest, observation: Observation) -> FrameRequest:
    """`frame` with the held object's pixels dropped; the frame itself when nothing held is in view."""
    ids = held_tree(observation)
    drop = [i.id for i in frame.instances if i.object_id in ids]
    if not drop or frame.segmentation is None:
        return frame
    import numpy as np

    shape = (frame.height, frame.width)
    seg = decode_segmentation(frame.segmentation, shape)
    mask = np.isin(seg, drop)
    seg[mask] = 0
    update = {"segmentation": encode_segmentation(seg),
              "instances": [i for i in frame.instances if i.id not in drop]}
    if frame.depth is not None:
        depth = decode_depth(frame.depth, shape).copy()
        depth[mask] = 0.0
        update["depth"] = encode_depth(depth)
    return frame.model_copy(update=update)
