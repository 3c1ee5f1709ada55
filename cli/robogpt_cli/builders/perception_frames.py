"""Training, validation and evaluation frames of the learned perception backend, rendered by the
built-in simulator (robogpt_simulator.render); perception's code takes them as arrays
(robogpt_perception.learned.data).

Worlds are ALFRED trajectories' initial scenes:

* train: the shipped `train_sample500` and `valid_seen` splits, floor plans whose number is not a
  multiple of 5 (`is_held_out`), every world in a fixed order;
* valid: the `unseen_dev` split's floor plans (FloorPlan5 / 210 / 305 / 420), the first
  `worlds_per_plan` worlds of each (sorted by trajectory key) — what thresholds are calibrated on;
* eval: the `unseen_test` split's floor plans (FloorPlan30 / 220 / 310 / 430), likewise — what every
  reported figure is measured on.

Appearance: `flat` (the renderer's colour per type) or `textured`, where world k of a set is drawn with
`appearance_seed(set, k)` (train / valid / eval seed ranges, disjoint: robogpt_simulator.appearance).
With `flat_every` = m > 0, every m-th training world (k % m == m - 1) is rendered flat instead, so that
the network also serves the simulator's flat default. Views: a random reachable cell, yaw in
{0, 90, 180, 270}, horizon in {0, 15, 30, 45, 60}, camera at the simulator's eye height, one seeded
generator per set. `side` < 300 area-averages the RGB (as the network's input does) and strides depth,
labels and instance ids.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Literal

import numpy as np
from robogpt_perception.learned.data import FrameSet, View, frame_set, is_held_out
from robogpt_perception.learned.evaluate import EVAL_SEED
from robogpt_perception.learned.model import INPUT_SIDE, classes
from robogpt_shared.alfred import load_split

HORIZONS = (0, 15, 30, 45, 60)
HORIZON_P = (0.15, 0.2, 0.35, 0.2, 0.1)
SPLITS = ("train_sample500", "valid_seen")
FrameSplit = Literal["train", "valid", "eval"]
AppearanceMode = Literal["flat", "textured"]
UNSEEN = {"valid": "unseen_dev", "eval": "unseen_test"}  # which shipped split gives a set's floor plans
WORLDS_PER_PLAN = 5
VALID_SEED = 4321  # of the validation frames' views


def source(split: FrameSplit = "train", appearance: AppearanceMode = "flat", flat_every: int = 0) -> str:
    """What the frames are (a weights card's `trained_on`)."""
    where = ("ALFRED train_sample500 + valid_seen scenes, floor plans whose number is not a multiple of 5"
             if split == "train" else f"ALFRED {UNSEEN[split]} scenes (unseen floor plans)")
    look = ("flat colours" if appearance == "flat" else
            f"textured, appearance seeds appearance_seed({split!r}, k) for world k"
            + (f", every world k with k % {flat_every} == {flat_every - 1} flat" if flat_every and split == "train" else ""))
    return f"the built-in simulator's box renderer; {where}; {look}"


def worlds(*, held_out: bool, splits: tuple[str, ...] = SPLITS) -> Iterator:
    """Initial worlds of the trajectories on held-out (or on training) floor plans, in a fixed order."""
    from robogpt_simulator.episode import episode_from_traj

    for split in splits:
        trajs = load_split(split)
        for key in sorted(trajs):
            raw = trajs[key]
            if is_held_out(raw["scene"]["floor_plan"]) == held_out:
                yield episode_from_traj(raw).world


def set_worlds(split: FrameSplit, *, worlds_per_plan: int | None = WORLDS_PER_PLAN) -> Iterator:
    """The worlds of a frame set, in a fixed order (train: all of them; valid / eval: the first
    `worlds_per_plan` of each unseen floor plan, None: all)."""
    if split == "train":
        yield from worlds(held_out=False)
        return
    per_plan: dict[str, int] = {}
    for world in worlds(held_out=True, splits=(UNSEEN[split],)):
        plan = world.floor_plan.name
        if worlds_per_plan is not None and per_plan.get(plan, 0) >= worlds_per_plan:
            continue
        per_plan[plan] = per_plan.get(plan, 0) + 1
        yield world


def class_labels(seg: np.ndarray, ids: dict[int, str], world) -> np.ndarray:
    index = {name: i for i, name in enumerate(classes())}
    lut = np.zeros(max(ids, default=0) + 1, dtype=np.uint8)
    for inst, object_id in ids.items():
        lut[inst] = index.get(world.objects[object_id].object_type, 0)
    return lut[seg]


def appearance_of(split: FrameSplit, mode: AppearanceMode, k: int, flat_every: int = 0):
    """The Appearance of world k of a set."""
    from robogpt_simulator.appearance import FLAT, Appearance, appearance_seed

    if mode == "flat" or (split == "train" and flat_every > 0 and k % flat_every == flat_every - 1):
        return FLAT
    return Appearance.textured(appearance_seed(split, k))


def _downsample(rgb: np.ndarray, side: int) -> np.ndarray:
    f = rgb.shape[0] // side
    h = side * f
    return rgb[:h, :h].reshape(side, f, side, f, 3).mean((1, 3)).round().astype(np.uint8)


def render_views(world, n: int, rng: np.random.Generator, *, side: int | None = None, appearance=None):
    """n (rgb, depth, labels, horizon, camera height, instance ids) views of one world."""
    from robogpt_simulator.appearance import FLAT
    from robogpt_simulator.render import render_frames

    cells = sorted(world.floor_plan.reachable)
    out = []
    for _ in range(n):
        cx, cz = cells[rng.integers(len(cells))]
        world.agent.x, world.agent.z = cx * 0.25, cz * 0.25
        world.agent.rotation = int(rng.integers(4)) * 90
        world.agent.horizon = int(rng.choice(HORIZONS, p=HORIZON_P))
        rgb, depth, seg, ids = render_frames(world, appearance=appearance or FLAT)
        labels = class_labels(seg, ids, world)
        if side is not None and side != rgb.shape[0]:
            step = rgb.shape[0] // side
            rgb = _downsample(rgb, side)
            depth, labels, seg = (a[::step, ::step][:side, :side] for a in (depth, labels, seg))
        out.append((rgb, depth, labels, world.agent.horizon, world.agent.camera_height, seg.astype(np.int32)))
    return out


def views(split: FrameSplit = "train", *, appearance: AppearanceMode = "flat", views_per_world: int, seed: int,
          side: int | None = INPUT_SIDE, max_worlds: int | None = None, worlds_per_plan: int | None = WORLDS_PER_PLAN,
          flat_every: int = 0, instances: bool = False) -> Iterator[View]:
    """`views_per_world` views of each world of a set in turn (the first `max_worlds`), one seeded generator."""
    rng = np.random.default_rng(seed)
    for k, world in enumerate(set_worlds(split, worlds_per_plan=worlds_per_plan)):
        if max_worlds is not None and k >= max_worlds:
            break
        look = appearance_of(split, appearance, k, flat_every)
        seed_k = look.seed if look.mode == "textured" else None
        for rgb, depth, labels, horizon, height, inst in render_views(world, views_per_world, rng, side=side,
                                                                      appearance=look):
            yield (rgb, depth, labels, horizon, height, world.floor_plan.name, inst if instances else None, seed_k)


def build(split: FrameSplit = "train", *, appearance: AppearanceMode = "flat", views_per_world: int, seed: int,
          side: int | None = INPUT_SIDE, max_worlds: int | None = None, worlds_per_plan: int | None = WORLDS_PER_PLAN,
          flat_every: int = 0, instances: bool = False) -> FrameSet:
    return frame_set(views(split, appearance=appearance, views_per_world=views_per_world, seed=seed, side=side,
                           max_worlds=max_worlds, worlds_per_plan=worlds_per_plan, flat_every=flat_every,
                           instances=instances),
                     source=source(split, appearance, flat_every))


def training_frames(cfg) -> FrameSet:
    """The frames `robogpt train perception` trains on: training floor plans, at the net's input side."""
    return build("train", appearance=cfg.appearance, views_per_world=cfg.views_per_world, seed=cfg.seed,
                 max_worlds=cfg.max_worlds, flat_every=cfg.flat_every)


def validation_frames(*, appearance: AppearanceMode = "textured", views_per_world: int = 2, seed: int = VALID_SEED,
                      worlds_per_plan: int | None = WORLDS_PER_PLAN, max_worlds: int | None = None) -> FrameSet:
    """The frames thresholds are calibrated on: unseen_dev floor plans, validation appearance seeds, 300 x 300."""
    return build("valid", appearance=appearance, views_per_world=views_per_world, seed=seed, side=None,
                 worlds_per_plan=worlds_per_plan, max_worlds=max_worlds, instances=True)


def evaluation_frames(*, appearance: AppearanceMode = "textured", views_per_world: int = 2, seed: int = EVAL_SEED,
                      worlds_per_plan: int | None = WORLDS_PER_PLAN, max_worlds: int | None = None) -> FrameSet:
    """The frames `robogpt perception eval` measures on: unseen_test floor plans, evaluation appearance
    seeds, at the full 300 x 300."""
    return build("eval", appearance=appearance, views_per_world=views_per_world, seed=seed, side=None,
                 worlds_per_plan=worlds_per_plan, max_worlds=max_worlds, instances=True)
