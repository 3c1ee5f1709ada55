"""The frames the `learned` backend's network is trained, calibrated and evaluated on, as arrays.

Perception does not render them: the caller gives a `FrameSet` (or a function that builds one, called
where the frames are needed), e.g. `robogpt train perception`, whose frames the CLI renders with the
built-in simulator (the CLI's builders/perception_frames.py). `frame_set` stacks per-view arrays into
one. A floor plan whose number is a multiple of 5 is held out (`is_held_out`): its frames are never
trained on (the unseen_dev floor plans give the validation frames, the unseen_test ones the
evaluation frames).
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

import numpy as np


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
    source: str = "frames given to train()"  # what made them (the weights card's `trained_on`)
    instances: np.ndarray | None = None  # (N, H, W) int32 simulator instance ids (0: the room), for AP
    appearance_seeds: list[int | None] = field(default_factory=list)  # per frame; None: flat colours

    def __len__(self) -> int:
        return len(self.rgb)


# One view: rgb (H, W, 3) uint8, depth (H, W) metres, labels (H, W) class index, horizon, camera height,
# floor plan; optionally then instance ids (H, W) and the appearance seed (None: flat colours)
View = tuple


# What train() and evaluate() take: the frames, or a function that builds them when they are needed
FrameSource = FrameSet | Callable[[], FrameSet]


def frame_set(views: Iterable[View], *, source: str = FrameSet.source) -> FrameSet:
    """One FrameSet of the views, in their order."""
    rgbs, depths, labels, horizons, heights, plans, insts, seeds = [], [], [], [], [], [], [], []
    for rgb, depth, lab, horizon, height, plan, *extra in views:
        rgbs.append(rgb)
        depths.append(depth)
        labels.append(lab)
        horizons.append(horizon)
        heights.append(height)
        plans.append(plan)
        if extra and extra[0] is not None:
            insts.append(extra[0])
        seeds.append(extra[1] if len(extra) > 1 else None)
    return FrameSet(np.stack(rgbs), np.stack(depths).astype(np.float32), np.stack(labels),
                    np.array(horizons, dtype=np.float32), np.array(heights, dtype=np.float32), plans, source,
                    np.stack(insts).astype(np.int32) if insts and len(insts) == len(rgbs) else None, seeds)


def resolve(frames: FrameSource) -> FrameSet:
    return frames if isinstance(frames, FrameSet) else frames()
