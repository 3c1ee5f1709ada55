"""The in-process client: the same async methods as robogpt_shared.clients.planner.PlannerClient,
calling a PlannerService directly (no HTTP), with the same errors and the same wire models.

It implements robogpt_shared.ports.PlannerPort (plan, backends, and the kit's lifecycle: warmup,
ready, aclose), so the agent can hold either. Built from a service, or from settings (default
`PlannerSettings()`), in which case it owns the service and `aclose()` closes it.
"""

from __future__ import annotations

from robogpt_shared.contracts.planner import (
    BackendsResponse,
    PlanBatchRequest,
    PlanBatchResponse,
    PlanRequest,
    PlanResponse,
)
from robogpt_shared.kit.lifecycle import InProcessAdapter

from robogpt_planner.service import PlannerService
from robogpt_planner.settings import PlannerSettings


class InProcessPlannerClient(InProcessAdapter):
    service = "planner"

    def __init__(self, service: PlannerService | None = None, settings: PlannerSettings | None = None) -> None:
        self._owned = service is None
        if service is None:
            from robogpt_planner.main import build_service

            service = build_service(settings or PlannerSettings())
        self._service = service

    # --- lifecycle (robogpt_shared.kit.lifecycle) ----------------------------------------------
    async def _warm(self) -> None:
        """Warm the service's backends (not again if the service already was)."""
        if not self._service.warmed_up:
            await self._service.warmup()

    async def ready(self) -> bool:
        """Whether a plan without a backend would be served now (the service's readiness)."""
        try:
            await self._service.ready()
        except RuntimeError:
            return False
        return True

    async def _close(self) -> None:
        """Close the service's backends if this client built the service (else its owner does)."""
        if self._owned:
            await self._service.aclose()

    # --- the planner API -----------------------------------------------------------------------

    async def plan(self, request: PlanRequest) -> PlanResponse:
        return await self._service.plan(PlanRequest.model_validate(request.model_dump()))

    async def plan_batch(self, request: PlanBatchRequest) -> PlanBatchResponse:
        return await self._service.plan_batch(PlanBatchRequest.model_validate(request.model_dump()))

    async def backends(self) -> BackendsResponse:
        return BackendsResponse(backends=self._service.info())
