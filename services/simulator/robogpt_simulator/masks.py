"""Interaction by mask, as ALFRED's ThorEnv.va_interact: the visible instance with the best IoU.

The mask is a base64 PNG of the frame's size (non-zero = selected). Every instance under the
mask is scored by IoU against its own pixels in the current segmentation; the held object and
objects that are not visible (further than 1.5 m, enclosed) are skipped; the best one is the target.
"""

from __future__ import annotations

import numpy as np
from robogpt_shared.contracts.simulator import InvalidMask, MaskTooLarge
from robogpt_shared.geometry import Camera, FrameDecodeError, decode_segmentation

from robogpt_simulator.render import render_frames
from robogpt_simulator.visibility import visibility
from robogpt_simulator.world import SimObject, World

MAX_MASK_B64 = 2_000_000


def decode_mask(text: str, camera: Camera) -> np.ndarray:
    if len(text) > MAX_MASK_B64:
        raise MaskTooLarge(f"mask payload over {MAX_MASK_B64} characters")
    try:
        image = decode_segmentation(text)
    except FrameDecodeError as exc:
        raise InvalidMask(f"mask is not a PNG image: {exc}") from None
    if image.shape[0] > camera.height or image.shape[1] > camera.width:
        raise MaskTooLarge(f"mask is {image.shape[0]}x{image.shape[1]}, the frame is {camera.height}x{camera.width}",
                           detail={"frame": [camera.height, camera.width], "mask": list(image.shape)})
    if image.shape != (camera.height, camera.width):
        raise InvalidMask(f"mask is {image.shape[0]}x{image.shape[1]}, the frame is {camera.height}x{camera.width}")
    mask = image > 0
    if not mask.any():
        raise InvalidMask("mask selects no pixel")
    return mask


def target_from_mask(world: World, mask: np.ndarray, camera: Camera) -> SimObject | None:
    _, _, seg, ids = render_frames(world, camera)
    vis = visibility(world, camera)
    under = np.unique(seg[mask])
    scores = []
    for inst in under.tolist():
        oid = ids.get(inst)
        if oid is None or oid == world.held or not vis.get(oid, (False, 0.0))[0]:
            continue
        pixels = seg == inst
        iou = np.logical_and(pixels, mask).sum() / np.logical_or(pixels, mask).sum()
        scores.append((iou, oid))
    if not scores:
        return None
    return world.objects[max(scores)[1]]
