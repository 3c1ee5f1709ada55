"""The frames the `learned` backend's networks are trained and evaluated on, as arrays.

Perception does not render them: the caller gives a `FrameSet` (or a function that builds one, called
where the frames are needed), e.g. `robogpt train perception`, whose frames the CLI renders with the
built-in simulator (the CLI's builders/perception_frames.py). `frame_set` stacks per-view arrays into
one. A floor plan whose number is a multiple of 5 is held out: its frames are only ever used for
evaluation (`is_held_out`).
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterable
from dataclasses import dataclass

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

    def __len__(self) -> int:
        return len(self.rgb)


# One view: rgb (H, W, 3) uint8, depth (H, W) metres, labels (H, W) class index, horizon, camera height, floor plan
View = tuple[np.ndarray, np.ndarray, np.ndarray, float, float, str]

# What train() and evaluate() take: the frames, or a function that builds them when they are needed
FrameSource = FrameSet | Callable[[], FrameSet]


def frame_set(views: Iterable[View], *, source: str = FrameSet.source) -> FrameSet:
    """One FrameSet of the views, in their order."""
    rgbs, depths, labels, horizons, heights, plans = [], [], [], [], [], []
    for rgb, depth, lab, horizon, height, plan in views:
        rgbs.append(rgb)
        depths.append(depth)
        labels.append(lab)
        horizons.append(horizon)
        heights.append(height)
        plans.append(plan)
    return FrameSet(np.stack(rgbs), np.stack(depths).astype(np.float32), np.stack(labels),
                    np.array(horizons, dtype=np.float32), np.array(heights, dtype=np.float32), plans, source)


def resolve(frames: FrameSource) -> FrameSet:
    return frames if isinstance(frames, FrameSet) else frames()
