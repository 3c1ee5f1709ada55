"""Thin routes: validate with the contract, call the service, return the model."""

from __future__ import annotations

from fastapi import APIRouter, Response
from robogpt_shared.contracts.backends import BackendListResponse
from robogpt_shared.contracts.simulator import (
    GoalResponse,
    ResetRequest,
    ResetResponse,
    StateResponse,
    StepRequest,
    StepResult,
    TrajectoryListResponse,
)

from robogpt_simulator.service import SimulatorService


def build_router(service: SimulatorService) -> APIRouter:
    router = APIRouter(tags=["simulator"])

    @router.post("/episodes", response_model=ResetResponse, status_code=201)
    def reset(request: ResetRequest) -> ResetResponse:
        return service.reset(request)

    @router.post("/episodes/{episode_id}/step", response_model=StepResult)
    def step(episode_id: str, request: StepRequest) -> StepResult:
        return service.step(episode_id, request.action)

    @router.get("/episodes/{episode_id}/state", response_model=StateResponse)
    def state(episode_id: str) -> StateResponse:
        return service.state(episode_id)

    @router.get("/episodes/{episode_id}/goal", response_model=GoalResponse)
    def goal(episode_id: str) -> GoalResponse:
        return service.goal(episode_id)

    @router.get("/episodes/{episode_id}/topdown.png", response_class=Response,
                responses={200: {"content": {"image/png": {}}}})
    def topdown(episode_id: str) -> Response:
        return Response(service.topdown(episode_id), media_type="image/png")

    @router.delete("/episodes/{episode_id}", status_code=204)
    def close(episode_id: str) -> Response:
        service.close(episode_id)
        return Response(status_code=204)

    @router.get("/trajectories/{split}", response_model=TrajectoryListResponse)
    def trajectories(split: str) -> TrajectoryListResponse:
        return service.trajectories(split)

    @router.get("/backends", response_model=BackendListResponse)
    def backends() -> BackendListResponse:
        """Every registered backend (installed here or not, and why not) and the one this service runs."""
        return service.backends()

    return router
