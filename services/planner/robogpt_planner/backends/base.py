"""The one interface every planner backend implements.

A backend turns a `PlanRequest` (instruction, optional environment `prefix`, optional step-by-step
`steps`, `options`) into a `BackendPlan`: the free-text subgoals it wrote (may be empty) and the
canonical steps. It raises the planner's `ServiceError`s (robogpt_shared.contracts.planner):
`UnplannableInstruction` (422) when it cannot make a valid plan from the text,
`BackendUnavailable` (503) when it cannot plan now, `InvalidModelOutput` (502) when a model answered
garbage. The service measures latency and fills in the response; backends do not.

Lifecycle: the service calls `warmup()` once in the background at start-up (load weights, fit a
classifier, connect); until it has returned, `is_ready()` is False and `/readyz` answers 503.
`is_ready()` must be cheap (no I/O): it is called on every request.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

from robogpt_shared.contracts.plan import PlanStep
from robogpt_shared.contracts.planner import PlanRequest
from robogpt_shared.kit.errors import ServiceError


@dataclass(frozen=True)
class BackendPlan:
    """What a backend returns for one request."""

    steps: list[PlanStep]
    subgoals: list[str] = field(default_factory=list)


@runtime_checkable
class PlannerBackend(Protocol):
    name: str  # registry name: "robo", "template", "hf", "openai"
    model: str  # what answered: a checkpoint path, a model id, "template-tfidf-svm@<hash>"

    async def warmup(self) -> None:
        """Load / fit / connect. Raise BackendUnavailable (with a clear message) if it cannot."""
        ...

    def is_ready(self) -> bool:
        """True once `warmup` succeeded."""
        ...

    def not_ready_reason(self) -> str | None:
        """Why the backend is not ready (shown by /readyz, /backends and 503 messages), else None."""
        ...

    async def plan(self, request: PlanRequest) -> BackendPlan: ...

    async def plan_batch(self, requests: Sequence[PlanRequest]) -> list[BackendPlan | ServiceError]:
        """One result per request, in order; an item that fails is its ServiceError, not a raise.
        A backend with no batched path returns `await plan_each(self, requests)`."""
        ...


async def plan_each(backend: PlannerBackend, requests: Sequence[PlanRequest]) -> list[BackendPlan | ServiceError]:
    """`plan_batch` for a backend that plans one request at a time."""
    out: list[BackendPlan | ServiceError] = []
    for request in requests:
        try:
            out.append(await backend.plan(request))
        except ServiceError as exc:
            out.append(exc)
    return out
