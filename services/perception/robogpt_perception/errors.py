"""The perception service's own error codes (beside the wire ones in robogpt_shared.contracts.perception).

They concern the service's configuration, not a request: a checkpoint that cannot serve. `/readyz`
reports them as `<code>: <message>` under its `model` check, and every frame request gets the same
error (503) until the service is restarted with a usable checkpoint.
"""

from __future__ import annotations

from robogpt_shared.kit.errors import Unavailable


class CheckpointNotFound(Unavailable):
    """PERCEPTION_ULTRALYTICS_MODEL is unset or names no file."""

    code = "checkpoint_not_found"


class InvalidCheckpoint(Unavailable):
    """The file is not a TorchScript ultralytics segmentation export, or its outputs do not fit the layout."""

    code = "invalid_checkpoint"


class InvalidLabelMap(Unavailable):
    """PERCEPTION_ULTRALYTICS_LABELS is unreadable, or maps a class to a type the ontology lacks."""

    code = "invalid_label_map"


class LabelsRequired(Unavailable):
    """No class of the checkpoint names an ontology type (class-agnostic, e.g. FastSAM) and no label map maps one."""

    code = "labels_required"
