"""The shared camera / pose conventions: checked against hand-computed geometry."""

import base64
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from robogpt_shared import geometry as g


def test_intrinsics_of_default_camera():
    cam = g.DEFAULT_CAMERA
    assert cam.fx == pytest.approx(150 / math.tan(math.radians(30)))
    assert cam.fx == pytest.approx(259.8076, abs=1e-3)
    assert (cam.cx, cam.cy) == (150.0, 150.0)
    assert g.camera_position(g.Pose(x=1, z=2))[1] == pytest.approx(1.576)


@pytest.mark.parametrize(
    ("rotation", "forward"),
    [(0, (0, 0, 1)), (90, (1, 0, 0)), (180, (0, 0, -1)), (270, (-1, 0, 0))],
)
def test_yaw_convention_clockwise_from_plus_z(rotation, forward):
    r = g.camera_rotation(g.Pose(x=0, z=0, rotation=rotation))
    np.testing.assert_allclose(r[:, 2], forward, atol=1e-12)
    # camera Y is down in the world when the horizon is level
    np.testing.assert_allclose(r[:, 1], (0, -1, 0), atol=1e-12)


def test_positive_horizon_looks_down():
    r = g.camera_rotation(g.Pose(x=0, z=0, horizon=30))
    assert r[1, 2] == pytest.approx(-0.5)
    assert r[2, 2] == pytest.approx(math.cos(math.radians(30)))


def test_point_ahead_projects_to_the_centre_and_right_is_plus_x():
    pose = g.Pose(x=0, z=0)
    uv, depth = g.project(np.array([[0.0, g.CAMERA_HEIGHT, 2.0], [0.5, g.CAMERA_HEIGHT, 2.0]]), pose)
    np.testing.assert_allclose(uv[0], (150, 150))
    assert depth[0] == pytest.approx(2.0)
    assert uv[1, 0] == pytest.approx(150 + g.DEFAULT_CAMERA.fx * 0.25)
    # a floor point ahead is below the centre (v grows downward)
    uv_floor, _ = g.project(np.array([0.0, 0.0, 3.0]), pose)
    assert uv_floor[1] > 150


def test_unproject_of_a_flat_wall_has_constant_z():
    pose = g.Pose(x=1.0, z=-2.0)
    pts = g.unproject(np.full((300, 300), 2.5), pose)
    np.testing.assert_allclose(pts[..., 2], 0.5)
    assert pts[0, 0, 0] < 1.0 < pts[0, -1, 0]  # left column is left of the agent
    assert pts[0, 0, 1] > pts[-1, 0, 1]  # top row is higher


def test_unproject_marks_missing_depth_nan():
    depth = np.full((300, 300), 1.0)
    depth[0, 0] = np.nan
    depth[0, 1] = 0.0
    depth[0, 2] = np.inf
    pts = g.unproject(depth, g.Pose(x=0, z=0))
    assert np.isnan(pts[0, :3]).all()
    assert np.isfinite(pts[1]).all()
    with pytest.raises(ValueError):
        g.unproject(np.ones((10, 10)), g.Pose(x=0, z=0))


@settings(max_examples=60, deadline=None)
@given(
    x=st.floats(-10, 10), z=st.floats(-10, 10),
    rotation=st.sampled_from([0, 90, 180, 270, 45.0]),
    horizon=st.sampled_from([-30, 0, 15, 30, 45, 60]),
    i=st.integers(0, 299), j=st.integers(0, 299), d=st.floats(0.1, 8.0),
)
def test_project_inverts_unproject(x, z, rotation, horizon, i, j, d):
    pose = g.Pose(x=x, z=z, rotation=rotation, horizon=horizon)
    depth = np.ones((300, 300))
    depth[i, j] = d
    pt = g.unproject(depth, pose)[i, j]
    uv, dd = g.project(pt, pose)
    np.testing.assert_allclose(uv, (j + 0.5, i + 0.5), atol=1e-6)
    assert dd == pytest.approx(d)


def test_codecs_round_trip():
    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 256, (300, 300, 3), dtype=np.uint8)
    np.testing.assert_array_equal(g.decode_rgb(g.encode_rgb(rgb), (300, 300)), rgb)
    seg = rng.integers(0, 2000, (300, 300))
    np.testing.assert_array_equal(g.decode_segmentation(g.encode_segmentation(seg), (300, 300)), seg)
    depth = rng.random((300, 300)).astype(np.float32) * 5
    np.testing.assert_array_equal(g.decode_depth(g.encode_depth(depth), (300, 300)), depth)
    # depth is float32 little-endian on the wire
    assert base64.b64decode(g.encode_depth(np.array([[1.0]])))[:4] == np.float32(1.0).astype("<f4").tobytes()


def test_a_frame_encoded_here_decodes_from_memory_to_what_decoding_gives(monkeypatch):
    monkeypatch.setattr(g.RECENT, "size", 12)  # as the in-process bundle sets it
    rng = np.random.default_rng(1)
    frames = {"rgb": (g.encode_rgb, g.decode_rgb, rng.integers(0, 256, (300, 300, 3), dtype=np.uint8)),
              "segmentation": (g.encode_segmentation, g.decode_segmentation,
                               rng.integers(0, 3000, (300, 300)).astype(np.int64)),
              "depth": (g.encode_depth, g.decode_depth, (rng.random((300, 300)) * 5).astype(np.float64))}
    for kind, (encode, decode, array) in frames.items():
        text = encode(array)
        remembered = decode(text, (300, 300))
        g.RECENT.clear()
        decoded = decode(text, (300, 300))
        assert remembered.dtype == decoded.dtype and remembered.shape == decoded.shape, kind
        np.testing.assert_array_equal(remembered, decoded)
        text = encode(array)
        decode(text, (300, 300))[:] = 0  # the caller owns what it gets: the memory is untouched
        np.testing.assert_array_equal(decode(text, (300, 300)), decoded)
        with pytest.raises(g.FrameShapeError):  # a remembered frame is checked like any other
            decode(text, (100, 100))
        if kind == "depth":
            assert decode(text, (150, 600)).shape == (150, 600)  # as many floats: a payload of that shape


def test_the_frame_memory_is_off_outside_the_in_process_bundle(monkeypatch):
    monkeypatch.setattr(g.RECENT, "size", 0)
    g.RECENT.clear()
    g.encode_depth(np.ones((4, 4)))
    assert g.RECENT._items == {}  # nothing kept, nothing copied


def test_decoders_reject_bad_payloads():
    rgb = np.zeros((20, 30, 3), dtype=np.uint8)
    with pytest.raises(g.FrameDecodeError):
        g.decode_rgb(g.encode_rgb(rgb), (300, 300))
    with pytest.raises(g.FrameDecodeError):
        g.decode_rgb("not base64 at all!!")
    with pytest.raises(g.FrameDecodeError):
        g.decode_rgb(base64.b64encode(b"GIF89a....").decode())
    with pytest.raises(g.FrameDecodeError):
        g.decode_segmentation(g.encode_rgb(rgb))  # 3 channels is not an id image
    with pytest.raises(g.FrameDecodeError):
        g.decode_depth(g.encode_depth(np.zeros((10, 10))), (300, 300))
