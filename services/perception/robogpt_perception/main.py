"""`create_app(settings)`: the factory uvicorn runs (`uvicorn --factory robogpt_perception.main:create_app`)."""

from __future__ import annotations

import asyncio
from pathlib import Path

from fastapi import FastAPI
from prometheus_client import CollectorRegistry
from redis.asyncio import Redis
from robogpt_shared.kit.app import create_service_app
from robogpt_shared.kit.health import ReadinessCheck

from robogpt_perception import __version__
from robogpt_perception.api import build_router
from robogpt_perception.backends import build_backend
from robogpt_perception.service import PerceptionMetrics, PerceptionService
from robogpt_perception.settings import PerceptionSettings
from robogpt_perception.store import RedisMapStore


def create_app(settings: PerceptionSettings | None = None) -> FastAPI:
    settings = settings or PerceptionSettings()
    redis = Redis.from_url(settings.redis_url)
    store = RedisMapStore(redis, prefix=settings.key_prefix, ttl_s=settings.map_ttl_s)
    backend = build_backend(
        settings.backend, threads=settings.learned_threads,
        weights_dir=Path(settings.learned_weights_dir) if settings.learned_weights_dir else None, settings=settings,
    )
    registry = CollectorRegistry()  # the service's own collectors, served beside the kit's on /metrics
    service = PerceptionService(settings, store, backend, PerceptionMetrics(registry))

    async def startup() -> None:
        await asyncio.to_thread(backend.warmup)

    async def model_loaded() -> None:
        error = getattr(backend, "load_error", None)  # a backend that keeps its load failure (ultralytics)
        if error is not None:
            raise RuntimeError(f"{error.code}: {error.message}")

    async def shutdown() -> None:
        await redis.aclose()

    app = create_service_app(
        name="perception",
        version=__version__,
        settings=settings,
        routers=[build_router(service)],
        readiness=[ReadinessCheck("redis", store.ping), ReadinessCheck("model", model_loaded)],
        startup=startup,
        shutdown=shutdown,
        description="Segmentation and depth into the episode's global semantic map (RoboSkill's eyes).",
    )
    app.state.metrics_registry.register(_Forward(registry))
    return app


class _Forward:
    """A collector that yields another registry's metrics, so /metrics shows both."""

    def __init__(self, registry: CollectorRegistry) -> None:
        self.registry = registry

    def collect(self):
        return self.registry.collect()
