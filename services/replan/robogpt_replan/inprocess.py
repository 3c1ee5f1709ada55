"""The in-process client: the same async methods as robogpt_shared.clients.replan.ReplanClient,
calling a ReplanService directly (no HTTP), with the same errors and the same wire models.

It implements robogpt_shared.ports.ReplanPort (replan, and the kit's lifecycle: warmup, ready,
aclose). Built from a service, or from settings (default `ReplanSettings(torch_threads=1)`: one torch
thread beside the other in-process services), in which case it owns the service and `aclose()`
closes it. `warmup()` loads the model and the ontology embeddings once, unless the service given
already has them.
"""

from __future__ import annotations

from robogpt_shared.contracts.backends import BackendListResponse
from robogpt_shared.contracts.replan import (
    ModelNotReady,
    ReplanBatchRequest,
    ReplanBatchResponse,
    ReplanRequest,
    ReplanResponse,
)
from robogpt_shared.kit.lifecycle import InProcessAdapter

from robogpt_replan.service import ReplanService
from robogpt_replan.settings import ReplanSettings


class InProcessReplanClient(InProcessAdapter):
    service = "replan"

    def __init__(self, service: ReplanService | None = None, settings: ReplanSettings | None = None) -> None:
        self._owned = service is None
        if service is None:
            from robogpt_replan.main import build_service

            service = build_service(settings or ReplanSettings(torch_threads=1))
        self._service = service

    # --- lifecycle (robogpt_shared.kit.lifecycle) ----------------------------------------------
    async def _warm(self) -> None:
        """Warm the service (not at all if it already is)."""
        if not self._service.matcher.ready:
            await self._service.warmup()

    async def ready(self) -> bool:
        """Whether a re-plan would be served now (the ontology embeddings are loaded)."""
        try:
            self._service.ready_check()
        except ModelNotReady:
            return False
        return True

    async def _close(self) -> None:
        """Close the service (its model's thread, the llm client) if this client built it."""
        if self._owned:
            await self._service.aclose()

    # --- the Re-Plan API -----------------------------------------------------------------------
    async def replan(self, request: ReplanRequest) -> ReplanResponse:
        return await self._service.replan(ReplanRequest.model_validate(request.model_dump()))

    async def replan_batch(self, request: ReplanBatchRequest) -> ReplanBatchResponse:
        return await self._service.replan_batch(ReplanBatchRequest.model_validate(request.model_dump()))

    async def backends(self) -> BackendListResponse:
        return self._service.backends()
