"""Planner settings (env prefix PLANNER_)."""

from __future__ import annotations

from pathlib import Path

from pydantic import Field
from pydantic_settings import SettingsConfigDict
from robogpt_shared.kit.settings import ServiceSettings
from robogpt_shared.paths import data_dir

PACKAGE_DATA = Path(__file__).parent / "data"
REPO_DATA = data_dir()


class PlannerSettings(ServiceSettings):
    model_config = SettingsConfigDict(env_prefix="PLANNER_", extra="ignore")

    port: int = 8001
    default_backend: str = Field("robo", description="used when a request names none; falls back to "
                                 "'template' when the robo weights are absent")
    backends: list[str] = Field(default_factory=lambda: ["robo", "template", "hf", "openai"],
                                description="backends to register (JSON list in the environment)")
    # robo: our own trained model (backends/robo.py); None = the package's weights/ folder
    robo_weights: Path | None = None
    robo_threads: int = Field(1, ge=1, le=16, description="torch threads of the robo model")
    template_goal_model: Path = PACKAGE_DATA / "template_goal.npz"
    template_steps_model: Path = PACKAGE_DATA / "template_steps.npz"
    # hf: a local transformers checkpoint (optionally a peft LoRA adapter on top)
    hf_model_path: Path | None = None
    hf_adapter_path: Path | None = None
    hf_device: str = "cpu"
    hf_dtype: str = Field("auto", pattern="^(auto|float32|float16|bfloat16)$",
                          description="auto: float32 on CPU, float16 on CUDA")
    # openai: any OpenAI-compatible server (vLLM, llama.cpp server)
    openai_base_url: str | None = None
    openai_model: str = "roboplanner"
    openai_api_key: str | None = None
    openai_json_schema: bool = Field(True, description="ask for JSON-schema-constrained output")
    openai_timeout_s: float = 30.0
    # Match stage (free-text subgoal -> canonical step)
    match_embeddings: bool = Field(True, description="use MiniLM sentence embeddings when installed")
    match_min_similarity: float = 0.55
    max_batch: int = 256
    micro_batch: int = Field(64, ge=0, le=1024, description="concurrent /plan requests planned together, at "
                                                           "most this many (0 or 1: each alone)")
