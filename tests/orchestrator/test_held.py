"""The held object's pixels never reach the map: depth 0, segmentation 0, instance dropped."""

from __future__ import annotations

import numpy as np

from robogpt_orchestrator.agent.held import without_held
from robogpt_shared.contracts.perception import FrameInstance, FrameRequest
from robogpt_shared.contracts.simulator import Observation
from robogpt_shared.geometry import Pose, decode_depth, decode_segmentation, encode_depth, encode_rgb, encode_segmentation

PILLOW, SOFA = "Pillow|+01.00|+00.50|+01.00", "Sofa|+02.00|+00.00|+01.00"


def frame() -> FrameRequest:
    seg = np.zeros((30, 30), np.uint16)
    seg[20:, 10:20] = 1  # the pillow in the hand, low in the middle
    seg[:10, :] = 2  # the sofa across the room
    depth = np.full((30, 30), 3.0, np.float32)
    depth[20:, 10:20] = 0.5
    return FrameRequest(rgb=encode_rgb(np.zeros((30, 30, 3), np.uint8)), depth=encode_depth(depth),
                        segmentation=encode_segmentation(seg),
                        instances=[FrameInstance(id=1, object_type="Pillow", object_id=PILLOW),
                                   FrameInstance(id=2, object_type="Sofa", object_id=SOFA)],
                        pose=Pose(x=0, z=0, rotation=0, horizon=30), step=3, width=30, height=30)


def observation(held: str | None) -> Observation:
    return Observation.model_construct(held_object=held, visible_objects=[])


def test_the_held_pillow_is_cut_out_and_the_sofa_kept():
    out = without_held(frame(), observation(PILLOW))
    seg = decode_segmentation(out.segmentation, (30, 30))
    depth = decode_depth(out.depth, (30, 30))
    assert not (seg == 1).any() and (seg == 2).sum() == 300
    assert np.all(depth[20:, 10:20] == 0) and np.all(depth[:20] == 3.0)
    assert [i.object_id for i in out.instances] == [SOFA]


def test_nothing_held_leaves_the_frame_as_it_is():
    f = frame()
    assert without_held(f, observation(None)) is f
