"""Perception settings, from PERCEPTION_* environment variables."""

from typing import Literal

from pydantic import Field
from pydantic_settings import SettingsConfigDict
from robogpt_shared.kit.settings import ServiceSettings


class PerceptionSettings(ServiceSettings):
    model_config = SettingsConfigDict(env_prefix="PERCEPTION_", extra="ignore")

    port: int = 8002
    redis_url: str = "redis://127.0.0.1:6379/0"
    key_prefix: str = "robogpt:perception:map:"
    map_ttl_s: int = Field(24 * 3600, ge=1)
    backend: Literal["gt", "learned", "ultralytics"] = "gt"
    learned_weights_dir: str | None = Field(None, description="default: the weights shipped in the package")
    learned_threads: int = Field(1, ge=1, le=64, description="torch threads of the learned and ultralytics backends")
    # the ultralytics backend (backends/ultralytics.py): a TorchScript export of a segmentation model
    ultralytics_model: str | None = Field(None, description="path of the *.torchscript checkpoint")
    ultralytics_labels: str | None = Field(None, description="JSON map class name (or index) -> ontology type or null")
    ultralytics_conf: float = Field(0.25, ge=0.0, le=1.0)
    ultralytics_iou: float = Field(0.7, gt=0.0, le=1.0)
    ultralytics_max_det: int = Field(100, ge=1, le=1000)
    ultralytics_depth: Literal["auto", "frame", "learned"] = "auto"
    # the map (see docs/perception.md): M x M cells of `resolution` metres around the origin
    resolution: float = Field(0.05, gt=0.0)
    map_size: int = Field(480, ge=16, le=2048)
    confirm_pixels: int = Field(50, ge=1)
    max_depth: float = Field(5.0, gt=0.0, description="depth readings farther than this are not mapped")
    obstacle_min_height: float = Field(0.15, ge=0.0, description="points above the floor by more are obstacles")
    obstacle_max_height: float = Field(1.8, gt=0.0, description="points higher than this do not block the agent")
    refresh_radius_cells: int = Field(2, ge=0, description="a target seen within this many cells of its blob keeps it")
    refresh_min_visible: float = Field(0.5, gt=0.0, le=1.0, description="share of a blob in view before it can be cleared")
    cas_retries: int = Field(16, ge=1)
