"""Perception backends: a decoded frame in, planar depth and instance segmentation out.

`gt` passes the simulator's ground truth through (the paper's "with ground truth information"
setting); `learned` predicts both from RGB; `ultralytics` runs a user-given TorchScript export of an
ultralytics segmentation model (depth from the frame or the learned depth net). Every backend implements `PerceptionBackend`;
`build_backend(name)` picks one. `warm_up` runs once in the app's startup task (readiness waits).
"""

from __future__ import annotations

from pathlib import Path
from typing import Protocol

from robogpt_perception.frames import Frame
from robogpt_perception.semantic_map import Observation
from robogpt_perception.settings import PerceptionSettings


class PerceptionBackend(Protocol):
    name: str

    def warm_up(self) -> None: ...

    def perceive(self, frame: Frame) -> Observation: ...


def build_backend(name: str, *, weights_dir: Path | None = None, threads: int = 1,
                  settings: PerceptionSettings | None = None) -> PerceptionBackend:
    if name == "gt":
        from robogpt_perception.backends.gt import GroundTruthBackend

        return GroundTruthBackend()
    if name == "learned":
        from robogpt_perception.backends.learned import LearnedBackend

        return LearnedBackend(weights_dir, threads)
    if name == "ultralytics":
        from robogpt_perception.backends.ultralytics import UltralyticsBackend

        s = settings or PerceptionSettings()
        return UltralyticsBackend(s.ultralytics_model, labels_path=s.ultralytics_labels, conf=s.ultralytics_conf,
                                  iou=s.ultralytics_iou, max_det=s.ultralytics_max_det, depth=s.ultralytics_depth,
                                  weights_dir=weights_dir, threads=threads)
    raise ValueError(f"unknown perception backend {name!r} (known: gt, learned, ultralytics)")
