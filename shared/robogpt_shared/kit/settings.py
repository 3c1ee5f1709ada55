"""The settings base: each service subclasses it with its own env prefix (PLANNER_, REPLAN_, ...)."""

from pydantic_settings import BaseSettings, SettingsConfigDict


class ServiceSettings(BaseSettings):
    model_config = SettingsConfigDict(extra="ignore")

    host: str = "127.0.0.1"
    port: int = 8000
    log_level: str = "INFO"
    max_body_bytes: int = 8 * 1024 * 1024
