"""Training and evaluation frames rendered by the built-in simulator (robogpt_simulator.render).

Worlds are ALFRED trajectories' initial scenes (the simulator's shipped `train_sample500` and
`valid_seen` splits). A floor plan whose number is a multiple of 5 is held out: its frames are
only ever used for evaluation. Views: a random reachable cell, yaw in {0, 90, 180, 270}, horizon
in {0, 15, 30, 45, 60}, camera at the simulator's eye height.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from robogpt_perception.learned.model import INPUT_SIDE, classes

HORIZONS = (0, 15, 30, 45, 60)
HORIZON_P = (0.15, 0.2, 0.35, 0.2, 0.1)


def is_held_out(floor_plan: str) -> bool:
    return int(re.sub(r"\D", "", floor_plan)) % 5 == 0


@dataclass
class FrameSet:
    rgb: np.ndarray  # (N, H, W, 3) uint8
    depth: np.ndarray  # (N, H, W) float32, metres
    labels: np.ndarray  # (N, H, W) uint8 class index (model.classes())
    horizons: np.ndarray  # (N,) degrees
    camera_heights: np.ndarray  # (N,) metres
    floor_plans: list[str]

    def __len__(self) -> int:
        return len(self.rgb)


def worlds(*, held_out: bool, splits: tuple[str, ...] = ("train_sample500", "valid_seen")) -> Iterator:
    """Initial worlds of the trajectories on held-out (or on training) floor plans, in a fixed order."""
    from robogpt_simulator.dataset import load_split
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
    """n (rgb, depth, labels) views of one world; `side` downsamples by striding (nearest)."""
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


def build(*, held_out: bool, views_per_world: int, seed: int, side: int | None = INPUT_SIDE,
          max_worlds: int | None = None) -> FrameSet:
    rng = np.random.default_rng(seed)
    rgbs, depths, labels, horizons, heights, plans = [], [], [], [], [], []
    for k, world in enumerate(worlds(held_out=held_out)):
        if max_worlds is not None and k >= max_worlds:
            break
        for rgb, depth, lab, horizon, height in render_views(world, views_per_world, rng, side=side):
            rgbs.append(rgb)
            depths.append(depth)
            labels.append(lab)
            horizons.append(horizon)
            heights.append(height)
            plans.append(world.floor_plan.name)
    return FrameSet(np.stack(rgbs), np.stack(depths).astype(np.float32), np.stack(labels),
                    np.array(horizons, dtype=np.float32), np.array(heights, dtype=np.float32), plans)
