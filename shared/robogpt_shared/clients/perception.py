"""Typed async client of the perception service (the episode's semantic map).

Errors come back as the classes of robogpt_shared.contracts.perception (`UnknownEpisode`,
`InvalidImage`, `FrameShapeMismatch`, `InvalidDepth`, `PoseOffMap`, `MapConflict`, ...).
Reads and deletes are retried on 502/503/504; a frame is not (it would extend the path twice).
`backends()` is `GET /backends`: every registered backend, installed there or not, and the active one.
The in-process client (robogpt_perception.inprocess.InProcessPerceptionClient) has the same methods.
"""

from __future__ import annotations

from robogpt_shared.contracts.backends import BackendListResponse
from robogpt_shared.contracts.perception import (
    CreateMapRequest,
    CreateMapResponse,
    DeleteMapResponse,
    FrameInstance,
    FrameRequest,
    FrameResponse,
    MapResponse,
)
from robogpt_shared.contracts.simulator import Observation
from robogpt_shared.kit.client import ServiceClient
from robogpt_shared.kit.errors import UpstreamError
from robogpt_shared.kit.logging import request_id_var


def object_type_of(object_id: str) -> str:
    """The type in an AI2-THOR objectId: "Apple|+01.00|..." -> Apple, "...|AppleSliced_1" -> AppleSliced."""
    parts = object_id.split("|")
    return parts[-1].split("_")[0] if len(parts) > 4 else parts[0]


def frame_request(observation: Observation) -> FrameRequest:
    """The POST /episodes/{id}/frames body for a simulator observation rendered with frames."""
    frames = observation.frames
    if frames is None:
        raise ValueError("the observation carries no frames (step the simulator with rendering on)")
    instances = [FrameInstance(id=int(i), object_type=object_type_of(oid), object_id=oid)
                 for i, oid in sorted(frames.instance_ids.items(), key=lambda kv: int(kv[0]))]
    return FrameRequest(rgb=frames.rgb, depth=frames.depth, segmentation=frames.segmentation, instances=instances,
                        pose=observation.pose, step=observation.step, width=frames.width, height=frames.height)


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

    async def backends(self) -> BackendListResponse:
        return await self.request("GET", "/backends", response_model=BackendListResponse, idempotent=True)
