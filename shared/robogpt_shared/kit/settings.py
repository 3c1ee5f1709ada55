"""The settings base: each service subclasses it with its own env prefix (PLANNER_, REPLAN_, ...)."""

from pydantic import AliasChoices, Field, field_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

INTERNAL_TOKEN_ENV = "ROBOGPT_INTERNAL_TOKEN"
INTERNAL_TOKEN_HEADER = "X-Internal-Token"


class ServiceSettings(BaseSettings):
    model_config = SettingsConfigDict(extra="ignore")

    host: str = "127.0.0.1"
    port: int = 8000
    log_level: str = "INFO"
    max_body_bytes: int = 8 * 1024 * 1024
    # The stack's shared secret (`robogpt up` and compose set it): an internal service with it set
    # answers only requests that carry it in X-Internal-Token (health, metrics and docs stay open).
    internal_token: str | None = Field(None, min_length=16, validation_alias=AliasChoices(INTERNAL_TOKEN_ENV))

    @field_validator("internal_token", mode="before")
    @classmethod
    def _unset_when_empty(cls, value: object) -> object:
        return None if value == "" else value
