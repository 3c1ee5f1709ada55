"""Simulator settings (env prefix SIMULATOR_)."""

from __future__ import annotations

from pydantic import Field
from pydantic_settings import SettingsConfigDict
from robogpt_shared.kit.settings import ServiceSettings

from robogpt_shared.alfred import DEFAULT_DIR


class SimulatorSettings(ServiceSettings):
    model_config = SettingsConfigDict(env_prefix="SIMULATOR_", extra="ignore")

    port: int = 8004
    backend: str = Field("builtin", description="builtin | ai2thor (needs the ai2thor extra and a GPU/X host)")
    trajectories_dir: str = Field(str(DEFAULT_DIR), description="folder of the shipped *.jsonl.zst trajectories")
    max_episodes: int = Field(64, ge=1, description="live episodes at once; past it a reset is 503 at_capacity")
    lease_s: float = Field(300.0, gt=0, le=86400, description="an episode no call has touched for this long is "
                                                              "dropped (its worker died)")
    max_body_bytes: int = 8 * 1024 * 1024  # an uploaded traj_data.json with masks can be a few MB
