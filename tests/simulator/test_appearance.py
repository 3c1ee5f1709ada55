"""The textured appearance (issue 22): seeded looks, disjoint seed splits, RGB-only changes, shading
per face, per-type colour distributions that overlap, rooms that vary by floor plan."""

import numpy as np
import pytest
from robogpt_shared.contracts.simulator import Action, ResetRequest
from robogpt_shared.geometry import decode_rgb
from robogpt_simulator import appearance
from robogpt_simulator.appearance import (
    APPEARANCE_SPLITS,
    FLAT,
    TILE,
    Appearance,
    Light,
    Material,
    appearance_seed,
    appearance_split,
    face_gains,
    new_look,
    type_families,
)
from robogpt_simulator.backends.builtin import BuiltinSimulator
from robogpt_simulator.render import render_frames

from tests.simulator.conftest import make_traj

FRIDGE = "Fridge|-02.10|+00.00|+01.09"
APPLE_POSE = ("Apple", (-1.85, 1.3, 1.0))


def _world(floor_plan: str = "FloorPlan1", **kw):
    sim = BuiltinSimulator(render=False)
    sim.reset(options=ResetRequest(traj_data=make_traj(floor_plan=floor_plan, poses=[APPLE_POSE], **kw), render=False))
    return sim.episode.world


def _poses(world):
    """A few views of the world: the start, turned, looking down, the fridge open."""
    yield
    world.agent.rotation = (world.agent.rotation + 90) % 360
    yield
    world.agent.horizon = 45
    yield
    world.agent.rotation = 270
    world.agent.horizon = 0
    world.objects[FRIDGE].is_open = True
    yield


def test_seed_splits_are_disjoint_and_cover_the_reset_seed_range():
    splits = list(APPEARANCE_SPLITS.values())
    for i, a in enumerate(splits):
        for b in splits[i + 1:]:
            assert a.stop <= b.start or b.stop <= a.start
    assert min(r.start for r in splits) == 0 and max(r.stop for r in splits) == 2**32
    assert sum(len(r) for r in splits) == 2**32
    train = {appearance_seed("train", k) for k in range(1000)}
    evaluation = {appearance_seed("eval", k) for k in range(1000)}
    assert len(train) == len(evaluation) == 1000 and not train & evaluation
    assert {appearance_split(s) for s in train} == {"train"}
    assert {appearance_split(s) for s in evaluation} == {"eval"}
    assert appearance_split(appearance_seed("valid", 7)) == "valid"
    with pytest.raises(ValueError):
        appearance_seed("eval", len(APPEARANCE_SPLITS["eval"]))
    with pytest.raises(ValueError):
        appearance_split(2**32)
    ResetRequest(appearance_seed=appearance_seed("eval", len(APPEARANCE_SPLITS["eval"]) - 1))  # the wire takes all


def test_same_seed_gives_identical_frames_and_different_seeds_differ():
    a, b = _world(), _world()
    seed = appearance_seed("eval", 0)
    for _ in _poses(a):
        b.agent.rotation, b.agent.horizon = a.agent.rotation, a.agent.horizon
        b.objects[FRIDGE].is_open = a.objects[FRIDGE].is_open
        x = render_frames(a, appearance=Appearance.textured(seed))
        y = render_frames(b, appearance=Appearance.textured(seed))
        assert all(np.array_equal(p, q) for p, q in zip(x[:3], y[:3])) and x[3] == y[3]
        other = render_frames(a, appearance=Appearance.textured(appearance_seed("eval", 1)))
        assert np.abs(x[0].astype(int) - other[0].astype(int)).mean() > 10


def test_appearance_changes_rgb_only():
    world = _world()
    for _ in _poses(world):
        flat = render_frames(world)
        for seed in (appearance_seed("train", 3), appearance_seed("eval", 3)):
            tex = render_frames(world, appearance=Appearance.textured(seed))
            assert np.array_equal(flat[1], tex[1]) and np.array_equal(flat[2], tex[2]) and flat[3] == tex[3]
            assert not np.array_equal(flat[0], tex[0])


def test_reset_carries_the_appearance_seed_and_flat_stays_the_default():
    traj = make_traj(poses=[APPLE_POSE])
    default = BuiltinSimulator().reset(options=ResetRequest(traj_data=traj))
    sim = BuiltinSimulator()
    textured = sim.reset(options=ResetRequest(traj_data=traj, appearance_seed=appearance_seed("eval", 5)))
    flat_rgb, world = decode_rgb(default.frames.rgb, (300, 300)), sim.episode.world
    assert np.array_equal(flat_rgb, render_frames(world, appearance=FLAT)[0])
    assert np.array_equal(decode_rgb(textured.frames.rgb, (300, 300)),
                          render_frames(world, appearance=Appearance.textured(appearance_seed("eval", 5)))[0])
    assert textured.frames.segmentation == default.frames.segmentation
    assert textured.frames.depth == default.frames.depth
    stepped = sim.step(Action(action="RotateLeft")).observation  # the look holds for the whole episode
    assert np.array_equal(decode_rgb(stepped.frames.rgb, (300, 300)),
                          render_frames(world, appearance=Appearance.textured(appearance_seed("eval", 5)))[0])


def test_shading_varies_by_face(monkeypatch):
    light = Light(np.array([0.48, 0.8, 0.36]), 1.0, 0.4, np.ones(3))
    gains = face_gains(light, 1.0)[:, 0]
    assert len(set(np.round(gains, 4))) >= 4  # +x, +y, +z lit differently; the faces turned away: ambient
    assert gains[2] == gains.max() and np.isclose(gains.min(), 0.4)  # the floor (+y) lit most, a ceiling ambient
    # one frame, every material plain mid grey, no vignette or noise: a pixel's colour is its face's gain
    world = _world()
    world.agent.z, world.agent.rotation, world.agent.horizon = 2.0, 240, 30  # the fridge's front and side in view
    look = new_look(99, world.floor_plan.name)
    look.noise_sigma, look.vignette = 0.0, 0.0
    grey = Material("grey", "plain", np.full(3, 128.0), np.full((TILE, TILE, 3), 128, dtype=np.uint8), 50.0)
    monkeypatch.setattr(appearance, "draw_material", lambda *a, **k: grey)
    monkeypatch.setitem(appearance._LOOKS, (99, world.floor_plan.name), look)
    rgb, _, seg, ids = render_frames(world, appearance=Appearance.textured(99))
    expected = {tuple(np.clip(128 * g + 0.5, 0, 255).astype(np.uint8)) for g in look.gains}
    colours = {tuple(c) for c in rgb.reshape(-1, 3)}
    assert colours <= expected and len(colours) >= 3
    fridge = next(k for k, v in ids.items() if v == FRIDGE)
    assert len({tuple(c) for c in rgb[seg == fridge]}) >= 2  # two of the fridge's faces in view, shaded apart


def test_light_and_camera_vary_between_episodes():
    looks = [new_look(appearance_seed("train", k), "FloorPlan1") for k in range(20)]
    directions = np.array([lk.light.direction for lk in looks])
    assert np.all(np.isclose(np.linalg.norm(directions, axis=1), 1.0)) and np.all(directions[:, 1] > 0.3)
    assert np.ptp(directions[:, 0]) > 1.0 and np.ptp(directions[:, 2]) > 1.0
    assert np.ptp([lk.exposure for lk in looks]) > 0.3 and np.ptp([lk.noise_sigma for lk in looks]) > 2.0


def _base_colours(obj_type: str, n: int) -> np.ndarray:
    out = []
    for k in range(n):
        look = new_look(appearance_seed("train", k), "FloorPlan1")
        out.append(look.materials[look.material(f"id:{obj_type}|+00.00|+00.00|+00.00", obj_type)].colour)
    return np.array(out)


def test_per_type_colour_distributions_overlap():
    mugs, bowls = _base_colours("Mug", 300), _base_colours("Bowl", 300)
    dist = np.linalg.norm(mugs[:, None] - bowls[None], axis=-1)
    assert (dist.min(axis=1) < 20).mean() > 0.5 and (dist.min(axis=0) < 20).mean() > 0.5
    # colour -> type is no function: a nearest-neighbour vote from the other type's half gets it wrong often
    train = np.concatenate([mugs[:150], bowls[:150]])
    label = np.array([0] * 150 + [1] * 150)
    test = np.concatenate([mugs[150:], bowls[150:]])
    nearest = np.linalg.norm(test[:, None] - train[None], axis=-1).argmin(axis=1)
    assert (label[nearest] == label).mean() < 0.8
    assert np.ptp(mugs, axis=0).min() > 100  # one type spans many colours
    # every type shares a material family with another
    fams = {t: {f for f, _ in type_families(t)} for t in ("Mug", "Bowl", "Apple", "Fridge", "CounterTop", "Vase",
                                                         "SoapBottle", "Television", "KeyChain", "Book")}
    assert all(any(fams[t] & fams[u] for u in fams if u != t) for t in fams)


def test_rooms_vary_by_floor_plan_and_furniture_of_a_type_matches_within_one():
    seed = appearance_seed("eval", 0)
    a, b = new_look(seed, "FloorPlan1"), new_look(seed, "FloorPlan2")
    floors = [lk.materials[lk.material(appearance.ROOM_FLOOR)] for lk in (a, b)]
    walls = [lk.materials[lk.material(appearance.ROOM_WALL)] for lk in (a, b)]
    assert not np.array_equal(floors[0].tile, floors[1].tile) and not np.array_equal(walls[0].tile, walls[1].tile)
    world = _world()
    counters = [o for o in world.objects.values() if o.object_type == "CounterTop"]
    apples = [o for o in world.objects.values() if o.object_type == "Apple"]
    assert len(counters) >= 2
    keys = {a.material_key(o.object_id, o.object_type, o.fixed) for o in counters}
    assert len(keys) == 1  # every counter of a kitchen alike
    assert a.material_key(apples[0].object_id, "Apple", apples[0].fixed).startswith("id:")


def test_materials_do_not_depend_on_the_order_they_are_met_in():
    keys = [f"id:Mug|+0{k}.00|+00.00|+00.00" for k in range(5)]
    a, b = new_look(7, "FloorPlan1"), new_look(7, "FloorPlan1")
    for k in keys:
        a.material(k, "Mug")
    for k in reversed(keys):
        b.material(k, "Mug")
    for k in keys:
        assert np.array_equal(a.materials[a.index[k]].tile, b.materials[b.index[k]].tile)
