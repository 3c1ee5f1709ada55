"""The appearance seeds of the built-in simulator's textured look, split in one place.

A reset's `appearance_seed` (ResetRequest) draws every material, the light and the camera of an
episode; training, validation and evaluation use disjoint ranges of the 32-bit seed space, so a net
trained on `train` seeds is never measured on a look it saw. The simulator renders from these
seeds (robogpt_simulator.appearance); the orchestrator picks an evaluation seed per episode
(`episode_appearance_seed`); perception's training frames take `train` and `valid` seeds.
"""

from __future__ import annotations

import zlib
from typing import Literal

APPEARANCE_SPLITS: dict[str, range] = {
    "train": range(0, 2**30),
    "valid": range(2**30, 2**31),
    "eval": range(2**31, 2**32),
}
Split = Literal["train", "valid", "eval"]


def appearance_seed(split: Split, index: int) -> int:
    """The `index`-th appearance seed of a split (episode k of an evaluation uses appearance_seed("eval", k))."""
    seeds = APPEARANCE_SPLITS[split]
    if not 0 <= index < len(seeds):
        raise ValueError(f"appearance seed index {index} outside 0..{len(seeds) - 1}")
    return seeds[index]


def appearance_split(seed: int) -> Split:
    """Which split an appearance seed belongs to."""
    for name, seeds in APPEARANCE_SPLITS.items():
        if seed in seeds:
            return name  # type: ignore[return-value]
    raise ValueError(f"appearance seed {seed} outside 0..2**32 - 1")


def episode_appearance_seed(task_key: str, seed: int) -> int:
    """An episode's evaluation appearance seed: a hash of what its task is and of its seed, so the
    same episode always looks the same and two tasks (or two seeds of one task) look different."""
    index = zlib.crc32(f"{task_key}\x00{seed}".encode()) % len(APPEARANCE_SPLITS["eval"])
    return appearance_seed("eval", index)
