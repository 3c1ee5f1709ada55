"""Typed async client of the perception service (the episode's semantic map).

Errors come back as the classes of robogpt_shared.contracts.perception (`UnknownEpisode`,
`InvalidImage`, `FrameShapeMismatch`, `InvalidDepth`, `PoseOffMap`, `MapConflict`, ...).
Reads and deletes are retried on 502/503/504; a frame is not (it would extend the path twice).
"""

from __future__ import annotations

from robogpt_shared.contracts.perception import (
    CreateMapRequest,
    CreateMapResponse,
    DeleteMapResponse,
    FrameRequest,
    FrameResponse,
    MapResponse,
)
from robogpt_shared.kit.client import ServiceClient
from robogpt_shared.kit.errors import UpstreamError
from robogpt_shared.kit.logging import request_id_var


class PerceptionClient(ServiceClient):
    service = "perception"

    async def create_map(self, episode_id: str, request: CreateMapRequest) -> CreateMapResponse:
        # creating the same configuration twice answers the existing map, so a retry is safe
        return await self.request("POST", f"/episodes/{episode_id}/map", json=request,
                                  response_model=CreateMapResponse, idempotent=True)

    async def post_frame(self, episode_id: str, frame: FrameRequest) -> FrameResponse:
        return await self.request("POST", f"/episodes/{episode_id}/frames", json=frame, response_model=FrameResponse)

    async def get_map(self, episode_id: str) -> MapResponse:
        return await self.request("GET", f"/episodes/{episode_id}/map", response_model=MapResponse, idempotent=True)

    async def map_png(self, episode_id: str) -> bytes:
        headers = {"Accept": "image/png"}
        if rid := request_id_var.get():
            headers["X-Request-ID"] = rid
        response = await self._http.get(f"/episodes/{episode_id}/map", headers=headers)
        if not response.is_success:
            raise self._error(response)
        if not response.content.startswith(b"\x89PNG"):
            raise UpstreamError("perception answered a map that is not a PNG")
        return response.content

    async def delete_map(self, episode_id: str) -> DeleteMapResponse:
        return await self.request("DELETE", f"/episodes/{episode_id}/map", response_model=DeleteMapResponse,
                                  idempotent=True)
