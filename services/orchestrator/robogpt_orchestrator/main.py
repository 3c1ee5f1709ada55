"""`create_app(settings)`: the orchestrator's FastAPI app (run with `uvicorn --factory`)."""

from __future__ import annotations

import httpx
import redis.asyncio as aioredis
from fastapi import FastAPI

from robogpt_shared.kit.app import create_service_app
from robogpt_shared.kit.health import ReadinessCheck
from robogpt_shared.store import EpisodeStore
from robogpt_orchestrator import __version__
from robogpt_orchestrator.api import build_router
from robogpt_orchestrator.queue import ensure_group
from robogpt_orchestrator.service import EpisodeService
from robogpt_orchestrator.settings import OrchestratorSettings

DOWNSTREAM = ("planner", "perception", "replan", "simulator")


def _downstream_check(name: str, url: str, http: httpx.AsyncClient) -> ReadinessCheck:
    async def check() -> None:
        try:
            r = await http.get(f"{url.rstrip('/')}/readyz")
        except httpx.HTTPError as exc:
            raise RuntimeError(f"unreachable: {type(exc).__name__}") from exc
        if r.status_code != 200:
            raise RuntimeError(f"not ready ({r.status_code})")

    return ReadinessCheck(name, check)


def create_app(settings: OrchestratorSettings | None = None) -> FastAPI:
    settings = settings or OrchestratorSettings()
    redis = aioredis.Redis.from_url(settings.redis_url)
    store = EpisodeStore(redis, prefix=settings.redis_prefix, ttl_s=settings.episode_ttl_s)
    service = EpisodeService(store, redis, idempotency_ttl_s=settings.idempotency_ttl_s)
    http = httpx.AsyncClient(timeout=1.5)
    group_ready = {"done": False}

    async def redis_check() -> None:
        await redis.ping()
        if not group_ready["done"]:
            await ensure_group(redis, settings.redis_prefix)
            group_ready["done"] = True

    checks = [ReadinessCheck("redis", redis_check)]
    if settings.check_downstream:
        checks += [_downstream_check(n, getattr(settings, f"{n}_url"), http) for n in DOWNSTREAM]

    async def shutdown() -> None:
        await http.aclose()
        await redis.aclose()

    return create_service_app(
        name="orchestrator",
        version=__version__,
        settings=settings,
        routers=[build_router(service)],
        readiness=checks,
        shutdown=shutdown,
        description="Episodes: plan, act subgoal by subgoal, re-plan, score with ALFRED's metrics.",
    )
