"""Perception backends: a decoded frame in, planar depth and instance segmentation out.

`gt` passes the simulator's ground truth through (the paper's "with ground truth information"
setting); `learned` predicts both from RGB. Every backend implements `PerceptionBackend`;
`build_backend(name)` picks one. `warm_up` runs once in the app's startup task (readiness waits).
"""

from __future__ import annotations

from pathlib import Path
from typing import Protocol

from robogpt_perception.frames import Frame
from robogpt_perception.semantic_map import Observation


class PerceptionBackend(Protocol):
    name: str

    def warm_up(self) -> None: ...

    def perceive(self, frame: Frame) -> Observation: ...


def build_backend(name: str, *, weights_dir: Path | None = None, threads: int = 1) -> PerceptionBackend:
    if name == "gt":
        from robogpt_perception.backends.gt import GroundTruthBackend

        return GroundTruthBackend()
    if name == "learned":
        from robogpt_perception.backends.learned import LearnedBackend

        return LearnedBackend(weights_dir, threads)
    raise ValueError(f"unknown perception backend {name!r} (known: gt, learned)")
