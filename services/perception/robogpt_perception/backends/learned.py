"""The `learned` backend: class segmentation and depth predicted from RGB (and the camera's pitch
and height, from the pose) by the two small networks of robogpt_perception.learned (weights
committed in learned/weights/).

Each predicted class present in the frame becomes one instance (id = class index), so pixel
counts per type and the map channels work as with `gt`; object ids are unknown (None).
"""

from __future__ import annotations

import threading
from pathlib import Path

import numpy as np
from robogpt_shared.contracts.perception import ModelNotLoaded

from robogpt_perception.backends import PerceptionBackend
from robogpt_perception.frames import Frame
from robogpt_perception.semantic_map import Observation
from robogpt_perception.settings import PerceptionSettings


class LearnedBackend(PerceptionBackend):
    name = "learned"

    def __init__(self, weights_dir: Path | None = None, threads: int = 1) -> None:
        self.weights_dir = weights_dir
        self.threads = threads
        self._nets = None
        self._lock = threading.Lock()

    def warmup(self) -> None:
        import torch

        from robogpt_perception.learned.model import classes, load

        torch.set_num_threads(self.threads)
        seg, depth, card = load(self.weights_dir)
        self._nets = (seg, depth)
        self.card = card
        self._classes = classes()

    def perceive(self, frame: Frame) -> Observation:
        if self._nets is None:
            raise ModelNotLoaded("the learned perception model is still loading")
        import torch

        from robogpt_perception.learned.model import predict

        with self._lock, torch.inference_mode():  # one frame at a time: the nets use fixed threads
            labels, depth = predict(*self._nets, torch.from_numpy(np.ascontiguousarray(frame.rgb))[None],
                                    frame.rgb.shape[:2], [frame.pose.horizon], [frame.pose.camera_height])
        ids = labels[0].numpy().astype(np.int32)
        present = np.nonzero(np.bincount(ids.ravel(), minlength=len(self._classes)))[0]
        return Observation(
            depth=depth[0].numpy().astype(np.float32), instance_ids=ids,
            instance_types={int(k): self._classes[k] for k in present if k > 0},
            camera=frame.camera,
        )


def create(*, weights_dir: Path | None = None, threads: int = 1,
           settings: PerceptionSettings | None = None) -> LearnedBackend:
    """The registry's factory (backends.PERCEPTION_BACKENDS)."""
    return LearnedBackend(weights_dir, threads)
