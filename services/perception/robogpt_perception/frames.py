"""Decoding and checking a `FrameRequest` before any backend or map sees it.

Every failure is a 4xx `ServiceError` with its own code; nothing here touches the stored map.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from robogpt_shared import geometry
from robogpt_shared.contracts.perception import (
    DuplicateInstance,
    FrameRequest,
    FrameShapeMismatch,
    InvalidDepth,
    InvalidImage,
    UnknownInstance,
)
from robogpt_shared.ontology.model import canonical_type


@dataclass(frozen=True)
class Frame:
    rgb: np.ndarray  # (H, W, 3) uint8
    depth: np.ndarray | None  # (H, W) float32, metres, 0 = no reading
    segmentation: np.ndarray | None  # (H, W) int32 instance ids, 0 = nothing
    instances: dict[int, tuple[str | None, str | None]]  # id -> (ontology type or None, object id)
    camera: geometry.Camera
    pose: geometry.Pose
    step: int


def _decode(kind: str, fn, *args):
    try:
        return fn(*args)
    except geometry.FrameShapeError as exc:
        raise FrameShapeMismatch(f"{kind}: {exc}", detail={"field": kind}) from exc
    except geometry.FrameDecodeError as exc:
        raise InvalidImage(f"{kind}: {exc}", detail={"field": kind}) from exc


def decode_frame(req: FrameRequest) -> Frame:
    shape = (req.height, req.width)
    camera = geometry.Camera(width=req.width, height=req.height)
    rgb = _decode("rgb", geometry.decode_rgb, req.rgb, shape)
    depth = None
    if req.depth is not None:
        depth = _decode("depth", geometry.decode_depth, req.depth, shape)
        bad = ~np.isfinite(depth) | (depth < 0)
        if bad.any():
            raise InvalidDepth(
                "depth must be finite and >= 0 metres (0 = no reading)",
                detail={"bad_pixels": int(bad.sum()), "nan_pixels": int(np.isnan(depth).sum())},
            )
    instances: dict[int, tuple[str | None, str | None]] = {}
    for inst in req.instances:
        if inst.id in instances:
            raise DuplicateInstance(f"instance id {inst.id} listed twice", detail={"id": inst.id})
        instances[inst.id] = (canonical_type(inst.object_type), inst.object_id)
    segmentation = None
    if req.segmentation is not None:
        segmentation = _decode("segmentation", geometry.decode_segmentation, req.segmentation, shape)
        present = np.unique(segmentation)
        unknown = [int(i) for i in present if i != 0 and int(i) not in instances]
        if unknown:
            raise UnknownInstance(
                "the segmentation holds ids the instances list does not name", detail={"ids": unknown[:20]}
            )
    return Frame(rgb=rgb, depth=depth, segmentation=segmentation, instances=instances,
                 camera=camera, pose=req.pose, step=req.step)
