"""Thin routes: validate with the contract, call the service, return the model."""

from __future__ import annotations

from fastapi import APIRouter, Request, Response, status
from robogpt_shared.contracts.backends import BackendListResponse
from robogpt_shared.contracts.perception import (
    CreateMapRequest,
    CreateMapResponse,
    DeleteMapResponse,
    FrameRequest,
    FrameResponse,
    MapResponse,
)

from robogpt_perception.service import PerceptionService


def build_router(service: PerceptionService) -> APIRouter:
    top = APIRouter(tags=["perception"])

    @top.get("/backends", response_model=BackendListResponse)
    async def backends() -> BackendListResponse:
        """Every registered backend (installed here or not, and why not) and the one this service runs."""
        return service.backends()

    router = APIRouter(prefix="/episodes/{episode_id}", tags=["perception"])

    @router.post("/map", response_model=CreateMapResponse, status_code=status.HTTP_201_CREATED,
                 responses={200: {"model": CreateMapResponse, "description": "the same map already existed"}})
    async def create_map(episode_id: str, body: CreateMapRequest, response: Response) -> CreateMapResponse:
        created = await service.create_map(episode_id, body)
        if not created.created:
            response.status_code = status.HTTP_200_OK
        return created

    @router.post("/frames", response_model=FrameResponse)
    async def post_frame(episode_id: str, body: FrameRequest) -> FrameResponse:
        return await service.process_frame(episode_id, body)

    @router.get("/map", response_model=MapResponse,
                responses={200: {"content": {"image/png": {}}, "description": "JSON, or a PNG with Accept: image/png"}})
    async def get_map(episode_id: str, request: Request) -> MapResponse | Response:
        accept = request.headers.get("accept", "")
        if "image/png" in accept and "application/json" not in accept:
            return Response(await service.map_png(episode_id), media_type="image/png")
        return await service.get_map(episode_id)

    @router.delete("/map", response_model=DeleteMapResponse)
    async def delete_map(episode_id: str) -> DeleteMapResponse:
        return await service.delete_map(episode_id)

    top.include_router(router)
    return top
