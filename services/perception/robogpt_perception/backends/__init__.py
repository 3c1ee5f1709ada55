"""Perception backends: a decoded frame in, planar depth and instance segmentation out.

`gt` passes the simulator's ground truth through (the paper's "with ground truth information"
setting). Every backend implements `PerceptionBackend`; `build_backend(name)` picks one.
"""

from __future__ import annotations

from typing import Protocol

from robogpt_perception.frames import Frame
from robogpt_perception.semantic_map import Observation


class PerceptionBackend(Protocol):
    name: str

    def perceive(self, frame: Frame) -> Observation: ...


def build_backend(name: str) -> PerceptionBackend:
    if name == "gt":
        from robogpt_perception.backends.gt import GroundTruthBackend

        return GroundTruthBackend()
    raise ValueError(f"unknown perception backend {name!r} (known: gt)")
