"""Thin routes of the planner API."""

from __future__ import annotations

from fastapi import APIRouter
from robogpt_shared.contracts.planner import (
    BackendsResponse,
    PlanBatchRequest,
    PlanBatchResponse,
    PlanRequest,
    PlanResponse,
)

from robogpt_planner.service import PlannerService

ERRORS = {
    422: {"description": "invalid_input (empty, over 2,000 characters, not text), unknown_backend, "
                         "unplannable_instruction"},
    502: {"description": "invalid_model_output (a model answered something that is not a valid plan)"},
    503: {"description": "backend_unavailable (not ready, weights or path missing, server down)"},
}


def build_router(service: PlannerService) -> APIRouter:
    router = APIRouter(tags=["planner"])

    @router.post("/plan", response_model=PlanResponse, responses=ERRORS)
    async def plan(request: PlanRequest) -> PlanResponse:
        """Instruction (+ environment prefix, + optional step-by-step text) → subgoals and canonical plan."""
        return await service.plan(request)

    @router.post("/plan/batch", response_model=PlanBatchResponse, responses=ERRORS)
    async def plan_batch(request: PlanBatchRequest) -> PlanBatchResponse:
        """Many instructions; an item that fails carries its error instead of failing the batch."""
        return await service.plan_batch(request)

    @router.get("/backends", response_model=BackendsResponse)
    async def backends() -> BackendsResponse:
        """The registered backends, the default, and why any is not ready."""
        return BackendsResponse(backends=service.info())

    return router
