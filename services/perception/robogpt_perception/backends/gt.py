"""The `gt` backend: depth and instance segmentation exactly as the simulator rendered them."""

from __future__ import annotations

from pathlib import Path

from robogpt_shared.contracts.perception import MissingGroundTruth

from robogpt_perception.backends import PerceptionBackend
from robogpt_perception.frames import Frame
from robogpt_perception.semantic_map import Observation
from robogpt_perception.settings import PerceptionSettings


class GroundTruthBackend(PerceptionBackend):
    name = "gt"

    def perceive(self, frame: Frame) -> Observation:
        missing = [n for n, v in (("depth", frame.depth), ("segmentation", frame.segmentation)) if v is None]
        if missing:
            raise MissingGroundTruth(
                f"the gt backend needs the frame's {' and '.join(missing)}", detail={"missing": missing}
            )
        return Observation(
            depth=frame.depth,
            instance_ids=frame.segmentation,
            instance_types={i: t for i, (t, _) in frame.instances.items() if t is not None},
            instance_object_ids={i: oid for i, (_, oid) in frame.instances.items()},
            camera=frame.camera,
        )


def create(*, weights_dir: Path | None = None, threads: int = 1,
           settings: PerceptionSettings | None = None) -> GroundTruthBackend:
    """The registry's factory (backends.PERCEPTION_BACKENDS): nothing to configure."""
    return GroundTruthBackend()
