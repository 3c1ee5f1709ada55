"""The semantic map against known geometry: frames ray-cast from boxes at known world positions."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from robogpt_perception.semantic_map import MapParams, Observation, SemanticMap
from robogpt_perception.synthetic import Box, render
from robogpt_shared import geometry as g

CHANNELS = ["obstacle", "explored", "Fridge", "Apple", "DiningTable", "Cabinet"]
FRIDGE = Box(2, "Fridge", (0.52, 0.0, 2.02), (1.32, 1.8, 2.62))  # faces off cell boundaries
TABLE = Box(3, "DiningTable", (-0.98, 0.0, 1.42), (0.02, 0.7, 2.22))
APPLE = Box(4, "Apple", (-0.61, 0.7, 1.71), (-0.51, 0.8, 1.81))
TYPES = {b.instance: b.object_type for b in (FRIDGE, TABLE, APPLE)}


def observe(pose, boxes, camera=g.DEFAULT_CAMERA):
    depth, ids = render(pose, boxes, camera)
    return Observation(depth=depth, instance_ids=ids, instance_types={b.instance: b.object_type for b in boxes},
                       camera=camera)


def cell_centres(smap, name):
    rows, cols = np.nonzero(smap.channel(name))
    return np.array([smap.world_of(r, c) for r, c in zip(rows, cols)])


def fresh(origin=(0.0, 0.0), **kw):
    return SemanticMap(CHANNELS, MapParams(**kw), origin)


def test_an_object_at_a_known_position_lands_in_its_cells():
    smap = fresh()
    pose = g.Pose(x=0.0, z=0.0, horizon=30)
    update = smap.integrate(observe(pose, [FRIDGE, TABLE, APPLE]), pose)
    res = smap.params.resolution
    for box in (FRIDGE, TABLE, APPLE):
        centres = cell_centres(smap, box.object_type)
        assert len(centres) > 0, box.object_type
        assert centres[:, 0].min() >= box.lo[0] - res and centres[:, 0].max() <= box.hi[0] + res
        assert centres[:, 1].min() >= box.lo[2] - res and centres[:, 1].max() <= box.hi[2] + res
    # the fridge's front face spans its whole width
    fridge = cell_centres(smap, "Fridge")
    assert fridge[:, 0].max() - fridge[:, 0].min() >= 0.8 - 2 * res
    # the fridge blocks, the floor in front of it is explored but free
    assert smap.channel("obstacle")[smap.cell_of(0.9, 2.01)]
    free = smap.cell_of(0.0, 1.0)
    assert smap.channel("explored")[free] and not smap.channel("obstacle")[free]
    # the apple on the table: its centroid is reported in world coordinates
    apple = next(i for i in update.instances if i.object_type == "Apple")
    assert apple.centroid[0] == pytest.approx(-0.55, abs=0.06)
    assert apple.centroid[1] == pytest.approx(0.8, abs=0.06)
    assert apple.cell == smap.cell_of(apple.centroid[0], apple.centroid[2])
    assert update.type_pixels["Apple"] == apple.pixels > 0


def test_nothing_behind_the_agent_or_beyond_max_depth_is_mapped():
    smap = fresh(max_depth=3.0)
    pose = g.Pose(x=0.0, z=0.0)
    far = Box(2, "Fridge", (-0.5, 0.0, 4.0), (0.5, 1.8, 4.5))
    behind = Box(5, "Cabinet", (-0.5, 0.0, -2.0), (0.5, 1.0, -1.0))
    smap.integrate(observe(pose, [far, behind]), pose)
    assert not smap.channel("Fridge").any()
    assert not smap.channel("Cabinet").any()
    explored = cell_centres(smap, "explored")
    assert explored[:, 1].min() > 0 and np.hypot(explored[:, 0], explored[:, 1]).max() < 3.0 / np.cos(np.radians(30)) + 0.1


def test_a_pose_rotated_90_degrees_gives_the_rotated_map():
    a, b = fresh(), fresh()
    pose_a = g.Pose(x=0.0, z=0.0, horizon=30)
    pose_b = g.Pose(x=0.0, z=0.0, rotation=90, horizon=30)
    # the same scene turned 90 degrees clockwise from above: (x, z) -> (z, -x)
    def turned(box):
        (x0, y0, z0), (x1, y1, z1) = box.lo, box.hi
        return Box(box.instance, box.object_type, (z0, y0, -x1), (z1, y1, -x0))
    boxes = [FRIDGE, TABLE, APPLE]
    a.integrate(observe(pose_a, boxes), pose_a)
    b.integrate(observe(pose_b, [turned(x) for x in boxes]), pose_b)
    for name in ["explored", "obstacle", "Fridge", "DiningTable", "Apple"]:
        expected = np.rot90(a.channel(name), k=1)
        got = b.channel(name)
        iou = (expected & got).sum() / (expected | got).sum()
        assert iou > 0.9, (name, iou)


def test_dynamic_update_clears_a_target_no_longer_seen_where_the_map_put_it():
    smap = fresh()
    pose = g.Pose(x=0.0, z=0.0, horizon=30)
    smap.integrate(observe(pose, [TABLE, APPLE]), pose)
    assert smap.channel("Apple").any()
    update = smap.integrate(observe(pose, [TABLE]), pose)  # someone took the apple
    assert update.cleared == ["Apple"]
    assert not smap.channel("Apple").any()
    assert smap.channel("DiningTable").any()


def test_dynamic_update_keeps_a_target_that_is_seen_or_hidden():
    smap = fresh()
    pose = g.Pose(x=0.0, z=0.0, horizon=30)
    smap.integrate(observe(pose, [TABLE, APPLE]), pose)
    cells = smap.channel("Apple").copy()
    assert smap.integrate(observe(pose, [TABLE, APPLE]), pose).cleared == []
    # looking the other way: the apple's cells are not in view, so nothing is cleared
    away = g.Pose(x=0.0, z=0.0, rotation=180, horizon=30)
    assert smap.integrate(observe(away, [TABLE]), away).cleared == []
    # a tall box between the agent and the table hides the apple: not in view, not cleared
    wall = Box(9, "Cabinet", (-1.5, 0.0, 0.6), (0.5, 2.0, 0.8))
    update = smap.integrate(observe(pose, [TABLE, wall]), pose)
    assert "Apple" not in update.cleared
    np.testing.assert_array_equal(smap.channel("Apple"), cells)


def test_moved_target_is_cleared_at_the_old_place_and_mapped_at_the_new():
    smap = fresh()
    pose = g.Pose(x=0.0, z=0.0, horizon=30)
    smap.integrate(observe(pose, [TABLE, APPLE]), pose)
    moved = Box(4, "Apple", (-0.2, 0.7, 1.5), (-0.1, 0.8, 1.6))
    update = smap.integrate(observe(pose, [TABLE, moved]), pose)
    assert update.cleared == ["Apple"]
    centres = cell_centres(smap, "Apple")
    assert centres[:, 0].min() >= -0.25 and centres[:, 0].max() <= -0.05


def test_points_off_the_map_are_dropped_and_blobs_are_reported():
    smap = SemanticMap(CHANNELS, MapParams(size=40), (0.0, 0.0))  # 2 m x 2 m
    pose = g.Pose(x=0.0, z=0.0, horizon=30)
    smap.integrate(observe(pose, [FRIDGE, APPLE, TABLE]), pose)  # the fridge is beyond 1 m
    assert not smap.channel("Fridge").any()
    assert smap.channel("explored").any()
    big = fresh()
    big.integrate(observe(pose, [TABLE, APPLE]), pose)
    [(cells, (x, z), cell)] = big.blobs("Apple")
    assert cells > 0 and x == pytest.approx(-0.55, abs=0.1) and z == pytest.approx(1.75, abs=0.15)
    assert big.channel("Apple")[cell]
    assert big.blobs("Fridge") == []


@settings(max_examples=25, deadline=None)
@given(
    x=st.floats(-1.0, 1.0), z=st.floats(-1.0, 1.0), rotation=st.sampled_from([0, 90, 180, 270]),
    horizon=st.sampled_from([0, 15, 30, 45, 60]), bx=st.floats(-2.5, 2.5), bz=st.floats(-2.5, 2.5),
    w=st.floats(0.1, 1.0), h=st.floats(0.1, 2.0),
)
def test_any_view_of_a_box_maps_inside_its_footprint(x, z, rotation, horizon, bx, bz, w, h):
    if abs(bx - x) < w / 2 + 0.3 and abs(bz - z) < w / 2 + 0.3:
        return  # the camera would be inside or touching the box
    box = Box(2, "Fridge", (bx - w / 2, 0.0, bz - w / 2), (bx + w / 2, h, bz + w / 2))
    smap = fresh()
    pose = g.Pose(x=x, z=z, rotation=rotation, horizon=horizon)
    smap.integrate(observe(pose, [box]), pose)
    explored = smap.channel("explored")
    for name in ("obstacle", "Fridge"):
        assert not (smap.channel(name) & ~explored).any(), name
    centres = cell_centres(smap, "Fridge")
    res = smap.params.resolution
    if len(centres):
        assert (np.abs(centres[:, 0] - bx) <= w / 2 + res).all()
        assert (np.abs(centres[:, 1] - bz) <= w / 2 + res).all()
        if h >= 0.3 and len(centres) >= 20:  # not a glimpse of a low corner: mostly obstacle
            assert smap.channel("obstacle")[smap.channel("Fridge")].mean() > 0.5
