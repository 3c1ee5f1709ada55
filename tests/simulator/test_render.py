"""Frames: shapes and codecs, depth consistent with the shared camera, segmentation, mask interaction."""

import numpy as np
from robogpt_shared.contracts.simulator import Action, ResetRequest
from robogpt_shared.geometry import (
    decode_depth,
    decode_rgb,
    decode_segmentation,
    encode_segmentation,
    unproject,
)
from robogpt_simulator.backends.builtin import BuiltinSimulator
from robogpt_simulator.render import render_frames
from robogpt_simulator.topdown import topdown_png

from tests.simulator.conftest import make_traj

FRIDGE = "Fridge|-02.10|+00.00|+01.09"


def _sim():
    sim = BuiltinSimulator()
    obs = sim.reset(options=ResetRequest(traj_data=make_traj(poses=[("Apple", (-1.85, 1.3, 1.0))])))
    return sim, obs


def test_frames_decode_to_300x300_and_depth_unprojects_onto_the_boxes():
    sim, obs = _sim()
    f = obs.frames
    rgb = decode_rgb(f.rgb, (300, 300))
    depth = decode_depth(f.depth, (300, 300))
    seg = decode_segmentation(f.segmentation, (300, 300))
    assert rgb.shape == (300, 300, 3) and depth.dtype == np.float32 and np.all(depth > 0)
    fridge_ids = [int(k) for k, v in f.instance_ids.items() if v == FRIDGE]
    assert fridge_ids, f.instance_ids
    pts = unproject(depth, obs.pose)[seg == fridge_ids[0]]
    box = sim.episode.world.objects[FRIDGE].box
    assert len(pts) > 500
    assert np.all(pts >= np.array(box.lo) - 1e-3) and np.all(pts <= np.array(box.hi) + 1e-3)
    for _ in range(2):
        obs = sim.step(Action(action="LookDown")).observation
    depth, seg = decode_depth(obs.frames.depth, (300, 300)), decode_segmentation(obs.frames.segmentation)
    room = unproject(depth, obs.pose)[seg == 0]
    assert np.isclose(room[:, 1].min(), 0.0, atol=1e-3)  # the room's floor is y = 0


def test_rendering_is_deterministic():
    a = render_frames(_sim()[0].episode.world)
    b = render_frames(_sim()[0].episode.world)
    assert all(np.array_equal(x, y) for x, y in zip(a[:3], b[:3])) and a[3] == b[3]


def test_closed_fridge_hides_the_apple_in_the_frame_too():
    sim, obs = _sim()
    apple = "Apple|-01.85|+01.30|+01.00"
    assert apple not in obs.frames.instance_ids.values()
    r = sim.step(Action(action="OpenObject", object_id=FRIDGE))
    assert apple in r.observation.frames.instance_ids.values()


def test_interaction_by_mask_picks_the_best_overlap():
    sim, obs = _sim()
    seg = decode_segmentation(obs.frames.segmentation)
    inst = next(int(k) for k, v in obs.frames.instance_ids.items() if v == FRIDGE)
    mask = encode_segmentation((seg == inst).astype(np.uint16))
    r = sim.step(Action(action="OpenObject", mask=mask))
    assert r.action_success and sim.episode.world.objects[FRIDGE].is_open
    apple = "Apple|-01.85|+01.30|+01.00"
    seg = decode_segmentation(r.observation.frames.segmentation)
    inst = next(int(k) for k, v in r.observation.frames.instance_ids.items() if v == apple)
    r = sim.step(Action(action="PickupObject", mask=encode_segmentation((seg == inst).astype(np.uint16))))
    assert r.action_success and r.observation.held_object == apple
    wall = encode_segmentation((seg == 0).astype(np.uint16))  # only the room under the mask
    r = sim.step(Action(action="PutObject", mask=wall))
    assert not r.action_success and "mask" in r.error_message


def test_topdown_png():
    sim, _ = _sim()
    png = topdown_png(sim.episode.world)
    assert png.startswith(b"\x89PNG") and len(png) > 1000
