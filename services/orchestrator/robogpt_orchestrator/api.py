"""Thin routes of the episodes API."""

from __future__ import annotations

from datetime import datetime
from typing import Annotated

import json

from fastapi import APIRouter, Header, Path, Query, Response
from fastapi.responses import StreamingResponse
from redis.exceptions import ConnectionError as RedisConnectionError
from redis.exceptions import TimeoutError as RedisTimeoutError

from robogpt_shared.contracts.orchestrator import (
    CreateEpisodeRequest,
    CreateEpisodeResponse,
    EpisodeListResponse,
    EpisodeResponse,
)
from robogpt_shared.kit.errors import InvalidInput
from robogpt_orchestrator.service import EpisodeService

FINISHED = {"succeeded", "failed", "cancelled"}
EpisodeId = Annotated[str, Path(min_length=1, max_length=128, pattern=r"^[A-Za-z0-9_-]+$")]


def build_router(service: EpisodeService) -> APIRouter:
    router = APIRouter(tags=["episodes"])

    @router.post("/episodes", status_code=202, response_model=CreateEpisodeResponse)
    async def create_episode(
        request: CreateEpisodeRequest,
        response: Response,
        idempotency_key: Annotated[str | None, Header(min_length=1, max_length=256)] = None,
    ) -> CreateEpisodeResponse:
        state, created = await service.create(request, idempotency_key)
        if not created:
            response.status_code = 200
        return CreateEpisodeResponse(episode_id=state.episode_id, status=state.status)

    @router.get("/episodes", response_model=EpisodeListResponse)
    async def list_episodes(
        before: datetime | None = None, limit: Annotated[int, Query(ge=1, le=200)] = 50
    ) -> EpisodeListResponse:
        return await service.list(before, limit)

    @router.get("/episodes/{episode_id}", response_model=EpisodeResponse)
    async def get_episode(episode_id: EpisodeId) -> EpisodeResponse:
        return await service.get(episode_id)

    @router.get(
        "/episodes/{episode_id}/events",
        response_class=StreamingResponse,
        responses={200: {"content": {"text/event-stream": {}}, "description": "server-sent events"}},
    )
    async def episode_events(
        episode_id: EpisodeId,
        last_event_id: Annotated[str | None, Header(pattern=r"^\d{1,20}-\d{1,20}$")] = None,
    ) -> StreamingResponse:
        """Progress as server-sent events (`status`, `step`, ...); ends when the episode ends."""
        if last_event_id and any(int(part) >= 2**64 for part in last_event_id.split("-")):
            raise InvalidInput("Last-Event-ID is not a stream id (two numbers below 2**64)",
                               detail={"last_event_id": last_event_id})
        await service.get(episode_id)  # 404 before the stream starts

        async def stream():
            yield ": stream of episode progress\n\n"
            try:
                async for item in service.events(episode_id, after=last_event_id or "0-0"):
                    if item is None:
                        yield ": keep-alive\n\n"
                        if (await service.get(episode_id)).status.finished:
                            return
                        continue
                    event_id, kind, data = item
                    yield f"id: {event_id}\nevent: {kind}\ndata: {json.dumps(data)}\n\n"
                    if kind == "status" and data.get("status") in FINISHED:
                        return
            except (RedisConnectionError, RedisTimeoutError):  # the stream ends cleanly; the client
                # reconnects with Last-Event-ID after `retry` ms and misses nothing
                yield "retry: 2000\nevent: unavailable\ndata: {\"code\": \"unavailable\"}\n\n"

        return StreamingResponse(stream(), media_type="text/event-stream",
                                 headers={"Cache-Control": "no-cache", "X-Accel-Buffering": "no"})

    @router.delete("/episodes/{episode_id}", response_model=EpisodeResponse)
    async def cancel_episode(episode_id: EpisodeId) -> EpisodeResponse:
        return await service.cancel(episode_id)

    return router
