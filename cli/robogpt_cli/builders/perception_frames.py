"""Training and evaluation frames of the learned perception backend, rendered by the built-in simulator
(robogpt_simulator.render); perception's training code takes them as arrays (robogpt_perception.learned.data).

Worlds are ALFRED trajectories' initial scenes (the shipped `train_sample500` and `valid_seen` splits).
A floor plan whose number is a multiple of 5 is held out (`is_held_out`): its frames are only ever used
for evaluation. Views: a random reachable cell, yaw in {0, 90, 180, 270}, horizon in {0, 15, 30, 45, 60},
camera at the simulator's eye height.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
from robogpt_perception.learned.data import FrameSet, View, frame_set, is_held_out
from robogpt_perception.learned.evaluate import EVAL_SEED
from robogpt_perception.learned.model import INPUT_SIDE, classes
from robogpt_perception.learned.train import TrainConfig
from robogpt_shared.alfred import load_split

HORIZONS = (0, 15, 30, 45, 60)
HORIZON_P = (0.15, 0.2, 0.35, 0.2, 0.1)
SPLITS = ("train_sample500", "valid_seen")


def source(held_out: bool) -> str:
    """What the frames are (a weights card's `trained_on`)."""
    return ("the built-in simulator's box renderer; ALFRED train_sample500 + valid_seen scenes, "
            f"floor plans whose number is {'' if held_out else 'not '}a multiple of 5")


def worlds(*, held_out: bool, splits: tuple[str, ...] = SPLITS) -> Iterator:
    """Initial worlds of the trajectories on held-out (or on training) floor plans, in a fixed order."""
    from robogpt_simulator.episode import episode_from_traj

    for split in splits:
        trajs = load_split(split)
        for key in sorted(trajs):
            raw = trajs[key]
            if is_held_out(raw["scene"]["floor_plan"]) == held_out:
                yield episode_from_traj(raw).world


def class_labels(seg: np.ndarray, ids: dict[int, str], world) -> np.ndarray:
    index = {name: i for i, name in enumerate(classes())}
    lut = np.zeros(max(ids, default=0) + 1, dtype=np.uint8)
    for inst, object_id in ids.items():
        lut[inst] = index.get(world.objects[object_id].object_type, 0)
    return lut[seg]


def render_views(world, n: int, rng: np.random.Generator, *, side: int | None = None):
    """n (rgb, depth, labels, horizon, camera height) views of one world; `side` downsamples by striding (nearest)."""
    from robogpt_simulator.render import render_frames

    cells = sorted(world.floor_plan.reachable)
    out = []
    for _ in range(n):
        cx, cz = cells[rng.integers(len(cells))]
        world.agent.x, world.agent.z = cx * 0.25, cz * 0.25
        world.agent.rotation = int(rng.integers(4)) * 90
        world.agent.horizon = int(rng.choice(HORIZONS, p=HORIZON_P))
        rgb, depth, seg, ids = render_frames(world)
        labels = class_labels(seg, ids, world)
        if side is not None and side != rgb.shape[0]:
            step = rgb.shape[0] // side
            rgb, depth, labels = rgb[::step, ::step], depth[::step, ::step], labels[::step, ::step]
        out.append((rgb, depth, labels, world.agent.horizon, world.agent.camera_height))
    return out


def views(*, held_out: bool, views_per_world: int, seed: int, side: int | None = INPUT_SIDE,
          max_worlds: int | None = None) -> Iterator[View]:
    """`views_per_world` views of each world in turn (the first `max_worlds`), one seeded generator."""
    rng = np.random.default_rng(seed)
    for k, world in enumerate(worlds(held_out=held_out)):
        if max_worlds is not None and k >= max_worlds:
            break
        for rgb, depth, labels, horizon, height in render_views(world, views_per_world, rng, side=side):
            yield rgb, depth, labels, horizon, height, world.floor_plan.name


def build(*, held_out: bool, views_per_world: int, seed: int, side: int | None = INPUT_SIDE,
          max_worlds: int | None = None) -> FrameSet:
    return frame_set(views(held_out=held_out, views_per_world=views_per_world, seed=seed, side=side,
                           max_worlds=max_worlds), source=source(held_out))


def training_frames(cfg: TrainConfig) -> FrameSet:
    """The frames `robogpt train perception` trains on: training floor plans, at the nets' input side."""
    return build(held_out=False, views_per_world=cfg.views_per_world, seed=cfg.seed, max_worlds=cfg.max_worlds)


def evaluation_frames(*, views_per_world: int = 2, seed: int = EVAL_SEED, max_worlds: int | None = None) -> FrameSet:
    """The frames `robogpt perception eval` measures on: held-out floor plans, at the full 300 x 300."""
    return build(held_out=True, views_per_world=views_per_world, seed=seed, side=None, max_worlds=max_worlds)
