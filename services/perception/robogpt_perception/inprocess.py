"""The in-process client: the methods of robogpt_shared.clients.perception.PerceptionClient, calling a
PerceptionService directly (no HTTP), with the same errors and the same wire models. It is a
`robogpt_shared.ports.PerceptionPort`.

Built from `PerceptionSettings` (redis_url, key_prefix, backend: the other fields as the service reads
them) it builds what the agent's in-process stack always used: the backend with one torch thread,
a Redis map store under `key_prefix` whose maps live an hour, and the service over both; `warmup()`
loads the backend's model once, `aclose()` closes the Redis connection it opened. Built from a
`PerceptionService`, it only calls it (the caller keeps its store).
"""

from __future__ import annotations

from pathlib import Path

from redis.asyncio import Redis
from robogpt_shared.contracts.backends import BackendListResponse
from robogpt_shared.contracts.perception import (
    CreateMapRequest,
    CreateMapResponse,
    DeleteMapResponse,
    FrameRequest,
    FrameResponse,
    MapResponse,
)
from robogpt_shared.kit.lifecycle import InProcessAdapter

from robogpt_perception.backends import build_backend
from robogpt_perception.service import PerceptionService
from robogpt_perception.settings import PerceptionSettings
from robogpt_perception.store import RedisMapStore

IN_PROCESS_THREADS = 1  # torch threads of the learned and ultralytics backends, beside every other service
IN_PROCESS_MAP_TTL_S = 3600  # an evaluation's episodes end within minutes; their maps go within the hour


def build_service(settings: PerceptionSettings) -> tuple[PerceptionService, Redis]:
    """The service the in-process stack runs, and the Redis connection it opened."""
    weights_dir = Path(settings.learned_weights_dir) if settings.learned_weights_dir else None
    backend = build_backend(settings.backend, weights_dir=weights_dir, threads=IN_PROCESS_THREADS, settings=settings)
    redis = Redis.from_url(settings.redis_url)
    store = RedisMapStore(redis, prefix=settings.key_prefix, ttl_s=IN_PROCESS_MAP_TTL_S)
    return PerceptionService(settings, store, backend), redis


class InProcessPerceptionClient(InProcessAdapter):
    service = "perception"

    def __init__(self, service: PerceptionService | None = None, settings: PerceptionSettings | None = None) -> None:
        self._redis: Redis | None = None  # the connection this client opened (and closes)
        if service is None:
            service, self._redis = build_service(settings or PerceptionSettings())
        self._service = service

    # --- lifecycle (robogpt_shared.kit.lifecycle) ----------------------------------------------
    async def _warm(self) -> None:
        """Load the backend's model (blocking, here)."""
        self._service.backend.warmup()

    async def ready(self) -> bool:
        """Warmed up, the model loaded without error, and Redis answering."""
        if not self._is_warm or getattr(self._service.backend, "load_error", None) is not None:
            return False
        try:
            await self._service.store.ping()
        except Exception:  # noqa: BLE001 - any failure to reach Redis means not ready
            return False
        return True

    async def _close(self) -> None:
        if self._redis is not None:
            await self._redis.aclose()

    # --- the port ------------------------------------------------------------------------------
    async def create_map(self, episode_id: str, request: CreateMapRequest) -> CreateMapResponse:
        # validated again, as the HTTP route would: a model built with model_construct is checked here too
        return await self._service.create_map(episode_id, CreateMapRequest.model_validate(request.model_dump()))

    async def post_frame(self, episode_id: str, frame: FrameRequest) -> FrameResponse:
        return await self._service.process_frame(episode_id, frame)

    async def get_map(self, episode_id: str) -> MapResponse:
        return await self._service.get_map(episode_id)

    async def map_png(self, episode_id: str) -> bytes:
        return await self._service.map_png(episode_id)

    async def delete_map(self, episode_id: str) -> DeleteMapResponse:
        return await self._service.delete_map(episode_id)

    async def backends(self) -> BackendListResponse:
        return self._service.backends()
