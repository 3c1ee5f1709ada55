"""Typed client of the orchestrator's episodes API."""

from __future__ import annotations

from datetime import datetime

from robogpt_shared.contracts.orchestrator import (
    CreateEpisodeRequest,
    CreateEpisodeResponse,
    EpisodeListResponse,
    EpisodeResponse,
)
from robogpt_shared.kit.client import ServiceClient


class OrchestratorClient(ServiceClient):
    service = "orchestrator"

    async def create_episode(
        self, request: CreateEpisodeRequest, *, idempotency_key: str | None = None
    ) -> CreateEpisodeResponse:
        # with a key the call is idempotent by contract, so it may be retried safely
        headers = {"Idempotency-Key": idempotency_key} if idempotency_key else None
        return await self.request(
            "POST", "/episodes", json=request, response_model=CreateEpisodeResponse,
            idempotent=idempotency_key is not None, headers=headers,
        )

    async def get_episode(self, episode_id: str) -> EpisodeResponse:
        return await self.request("GET", f"/episodes/{episode_id}", response_model=EpisodeResponse, idempotent=True)

    async def list_episodes(self, *, before: datetime | None = None, limit: int = 50) -> EpisodeListResponse:
        params: dict = {"limit": limit}
        if before is not None:
            params["before"] = before.isoformat()
        return await self.request("GET", "/episodes", params=params, response_model=EpisodeListResponse,
                                  idempotent=True)

    async def cancel_episode(self, episode_id: str) -> EpisodeResponse:
        return await self.request("DELETE", f"/episodes/{episode_id}", response_model=EpisodeResponse,
                                  idempotent=True)
