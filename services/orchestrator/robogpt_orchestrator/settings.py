from pathlib import Path

from pydantic import Field
from pydantic_settings import SettingsConfigDict

from robogpt_shared.kit.settings import ServiceSettings
from robogpt_shared.paths import data_dir


REPO_DATA = data_dir()


class OrchestratorSettings(ServiceSettings):
    model_config = SettingsConfigDict(env_prefix="ORCHESTRATOR_", extra="ignore")

    port: int = 8000
    redis_url: str = "redis://127.0.0.1:6379/0"
    redis_prefix: str = "robogpt"
    planner_url: str = "http://127.0.0.1:8001"
    perception_url: str = "http://127.0.0.1:8002"
    replan_url: str = "http://127.0.0.1:8003"
    simulator_url: str = "http://127.0.0.1:8004"
    episode_ttl_s: int = 7 * 24 * 3600
    idempotency_ttl_s: int = 24 * 3600
    check_downstream: bool = True
    data_dirs: list[Path] = Field(default_factory=lambda: [REPO_DATA],
                                  description="folders task files may be read from (JSON list in the environment)")
    api_token: str | None = Field(None, description="when set, every route but the health checks needs it")
    eval_dirs: list[Path] = Field(default_factory=list,
                                  description="folders the viewer lists evaluations from: each one, and each folder "
                                  "directly inside it, that holds a results.jsonl (JSON list in the environment)")
    viewer_replay_sessions: int = Field(8, ge=1, le=256, description="episodes the viewer keeps a replay open for")
    viewer_kept_frames: int = Field(1000, ge=1, le=1000, description="frames each replay keeps (about 19 kB each)")
    downstream_timeout_s: float = 30.0
    downstream_retries: int = 2
