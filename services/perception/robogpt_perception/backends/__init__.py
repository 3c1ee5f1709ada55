"""Perception backends: a decoded frame in, planar depth and instance segmentation out.

`gt` passes the simulator's ground truth through (the paper's "with ground truth information"
setting); `learned` predicts both from RGB; `ultralytics` runs a user-given TorchScript export of an
ultralytics segmentation model (depth from the frame or the learned depth net). Every backend implements
`PerceptionBackend`; `PERCEPTION_BACKENDS` (the kit's registry) lists them, installed here or not
(`GET /backends`), and `build_backend(name)` builds one. `warmup()` runs once, in the app's startup
task (readiness waits) or in the in-process client's `warmup()`; the base's does nothing.
"""

from __future__ import annotations

from pathlib import Path
from typing import Protocol

from robogpt_shared.kit.registry import Registry

from robogpt_perception.frames import Frame
from robogpt_perception.semantic_map import Observation
from robogpt_perception.settings import PerceptionSettings


class PerceptionBackend(Protocol):
    name: str

    def warmup(self) -> None:
        """Load what the first frame would otherwise wait for (models); blocking, run once."""
        return None

    def perceive(self, frame: Frame) -> Observation: ...


# Every factory is called as factory(weights_dir=..., threads=..., settings=...).
PERCEPTION_BACKENDS: Registry[PerceptionBackend] = Registry("perception")
PERCEPTION_BACKENDS.register("gt", "robogpt_perception.backends.gt:create",
                             summary="the simulator's depth and instance segmentation, passed through")
PERCEPTION_BACKENDS.register("learned", "robogpt_perception.backends.learned:create",
                             requires=("torch", "safetensors"),
                             summary="class segmentation and depth predicted from RGB by two small nets")
PERCEPTION_BACKENDS.register("ultralytics", "robogpt_perception.backends.ultralytics:create",
                             requires=("torch", "safetensors"),
                             summary="a TorchScript export of an ultralytics segmentation model")


def build_backend(name: str, *, weights_dir: Path | None = None, threads: int = 1,
                  settings: PerceptionSettings | None = None,
                  registry: Registry[PerceptionBackend] = PERCEPTION_BACKENDS) -> PerceptionBackend:
    """The backend `name` (`UnknownBackendName`, a ValueError, for an unregistered name;
    `BackendMissing` for one whose modules are not installed)."""
    return registry.build(name, weights_dir=weights_dir, threads=threads, settings=settings)
