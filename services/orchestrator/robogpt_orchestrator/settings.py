from pydantic_settings import SettingsConfigDict

from robogpt_shared.kit.settings import ServiceSettings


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
