"""Thin routes of the Re-Plan API."""

from __future__ import annotations

from fastapi import APIRouter

from robogpt_shared.contracts.backends import BackendListResponse
from robogpt_shared.contracts.replan import ReplanBatchRequest, ReplanBatchResponse, ReplanRequest, ReplanResponse
from robogpt_replan.service import ReplanService

ERRORS = {
    422: {"description": "invalid_input, unknown_candidate_type, llm_not_configured"},
    502: {"description": "llm_bad_response (llm strategy)"},
    503: {"description": "model_not_ready, llm_unavailable"},
}


def build_router(service: ReplanService) -> APIRouter:
    router = APIRouter(tags=["replan"])

    @router.post("/replan", response_model=ReplanResponse, responses=ERRORS)
    async def replan(request: ReplanRequest) -> ReplanResponse:
        """The most similar confirmed object for a target that was not found, or null."""
        return await service.replan(request)

    @router.post("/replan/batch", response_model=ReplanBatchResponse, responses=ERRORS)
    async def replan_batch(request: ReplanBatchRequest) -> ReplanBatchResponse:
        """Many re-plans; an item that fails carries its error instead of failing the batch."""
        return await service.replan_batch(request)

    @router.get("/backends", response_model=BackendListResponse)
    async def backends() -> BackendListResponse:
        """Every registered strategy (installed here or not, and why not) and the default one."""
        return service.backends()

    return router
