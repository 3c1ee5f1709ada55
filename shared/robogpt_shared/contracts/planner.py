"""Wire models and errors of the planner service (RoboPlanner): `POST /plan`, `POST /plan/batch`."""

from __future__ import annotations

from pydantic import ConfigDict, Field, field_validator, model_validator

from robogpt_shared.contracts.base import Contract
from robogpt_shared.contracts.plan import PlanStep
from robogpt_shared.kit.errors import InvalidInput, Unavailable, UpstreamError

MAX_INSTRUCTION_CHARS = 2000
MAX_BATCH = 256


class PlanOptions(Contract):
    """Generation options; backends without a sampler (template) ignore them."""

    temperature: float = Field(0.0, ge=0.0, le=2.0)
    max_new_tokens: int = Field(256, ge=1, le=4096)
    timeout_s: float | None = Field(None, gt=0.0, le=600.0, description="per-request upstream timeout")


def _text(value: str, what: str) -> str:
    if not value.strip():
        raise ValueError(f"{what} must not be empty or whitespace")
    return value


class PlanRequest(Contract):
    """One instruction to plan.

    `prefix` is environment context ("There is a stove and no microwave."); `steps` are optional
    step-by-step instructions (ALFRED's "high + low-level" setting); `backend` picks a registered
    backend (default: the service's default backend).
    """

    model_config = ConfigDict(json_schema_extra={"examples": [
        {"instruction": "Put a heated egg on the counter.", "prefix": "There is a stove and no microwave."}]})

    instruction: str = Field(..., min_length=1, max_length=MAX_INSTRUCTION_CHARS)
    prefix: str | None = Field(None, max_length=MAX_INSTRUCTION_CHARS)
    steps: list[str] | None = Field(None, max_length=64)
    backend: str | None = Field(None, min_length=1, max_length=64)
    options: PlanOptions | None = None

    @field_validator("instruction")
    @classmethod
    def _instruction(cls, value: str) -> str:
        return _text(value, "instruction")

    @field_validator("steps")
    @classmethod
    def _steps(cls, value: list[str] | None) -> list[str] | None:
        if value is not None:
            for s in value:
                if len(s) > MAX_INSTRUCTION_CHARS:
                    raise ValueError(f"a step instruction is longer than {MAX_INSTRUCTION_CHARS} characters")
        return value


class PlanResponse(Contract):
    """Free-text subgoals S_n (may be empty) and the canonical plan B_n they map to."""

    subgoals: list[str]
    plan: list[PlanStep]
    backend: str
    model: str
    latency_ms: float


class PlanBatchRequest(Contract):
    """Many instructions; `backend` applies to every item that does not name its own."""

    model_config = ConfigDict(json_schema_extra={"examples": [
        {"items": [{"instruction": "Put a clean bar of soap in the tub."},
                   {"instruction": "Move a bottle from the counter to the drawer.",
                    "steps": ["Walk to the left kitchen sink behind you.", "Grab a bottle from the sink.",
                              "Walk back and locate the bottom-left count drawer under the left sink.",
                              "Place the bottle in that drawer."]}]}]})

    items: list[PlanRequest] = Field(..., min_length=1, max_length=MAX_BATCH)
    backend: str | None = Field(None, min_length=1, max_length=64)


class PlanItemError(Contract):
    """Why one batch item has no plan (the same code and message `/plan` would answer with)."""

    code: str
    message: str
    status: int


class PlanBatchItem(Contract):
    """Exactly one of `result` / `error` is set."""

    result: PlanResponse | None = None
    error: PlanItemError | None = None

    @model_validator(mode="after")
    def _one_of(self) -> PlanBatchItem:
        if (self.result is None) == (self.error is None):
            raise ValueError("a batch item has exactly one of result / error")
        return self


class PlanBatchResponse(Contract):
    results: list[PlanBatchItem]
    latency_ms: float


class BackendInfo(Contract):
    name: str
    model: str
    ready: bool
    default: bool
    detail: str | None = None


class BackendsResponse(Contract):
    """`GET /backends`: the registered backends and whether each is ready."""

    backends: list[BackendInfo]


class UnknownBackend(InvalidInput):
    """The request named a backend that is not registered (422: a bad value in a valid request)."""

    code = "unknown_backend"


class BackendUnavailable(Unavailable):
    """The backend is registered but cannot plan now (weights missing, still loading, server down)."""

    code = "backend_unavailable"


class UnplannableInstruction(InvalidInput):
    """The instruction was read but no valid canonical plan could be made from it."""

    code = "unplannable_instruction"


class InvalidModelOutput(UpstreamError):
    """The model answered with something that does not map to a valid plan."""

    code = "invalid_model_output"
