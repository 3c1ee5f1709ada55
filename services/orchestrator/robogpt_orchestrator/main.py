"""`create_app(settings)`: the orchestrator's FastAPI app (run with `uvicorn --factory`)."""

from __future__ import annotations

import httpx
import redis.asyncio as aioredis
from fastapi import FastAPI

from robogpt_shared.clients.simulator import SimulatorClient
from robogpt_shared.kit.app import create_service_app
from robogpt_shared.kit.health import ReadinessCheck
from robogpt_shared.store import EpisodeStore
from robogpt_orchestrator import __version__
from robogpt_orchestrator.api import build_router
from robogpt_orchestrator.backends import perception_backend, planner_backends
from robogpt_orchestrator.queue import ensure_group
from robogpt_orchestrator.service import EpisodeService
from robogpt_orchestrator.settings import OrchestratorSettings
from robogpt_orchestrator.web.replay import ReplayCache
from robogpt_orchestrator.web.routes import build_web_router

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


def create_app(settings: OrchestratorSettings | None = None, *, replay_simulator=None) -> FastAPI:
    """`replay_simulator`: the simulator client the viewer replays episodes on (default: the
    simulator service at `simulator_url`; tests pass the in-process client)."""
    settings = settings or OrchestratorSettings()
    redis = aioredis.Redis.from_url(settings.redis_url)
    store = EpisodeStore(redis, prefix=settings.redis_prefix, ttl_s=settings.episode_ttl_s)
    service = EpisodeService(store, redis, idempotency_ttl_s=settings.idempotency_ttl_s,
                             data_dirs=list(settings.data_dirs),
                             planner_backends=planner_backends(settings.planner_url),
                             perception_backend=perception_backend(settings.perception_url))
    http = httpx.AsyncClient(timeout=1.5)
    group_ready = {"done": False}

    def simulator_client():
        return replay_simulator or SimulatorClient(settings.simulator_url, timeout=settings.downstream_timeout_s,
                                                   retries=settings.downstream_retries)

    replay = ReplayCache(simulator_client, owns_simulator=replay_simulator is None, max_sessions=settings.viewer_replay_sessions,
                         kept_frames=settings.viewer_kept_frames)
    viewer = build_web_router(service, store, replay, data_dirs=list(settings.data_dirs),
                              eval_dirs=list(settings.eval_dirs))

    async def redis_check() -> None:
        await redis.ping()
        if not group_ready["done"]:
            await ensure_group(redis, settings.redis_prefix)
            group_ready["done"] = True

    checks = [ReadinessCheck("redis", redis_check)]
    if settings.check_downstream:
        checks += [_downstream_check(n, getattr(settings, f"{n}_url"), http) for n in DOWNSTREAM]

    async def shutdown() -> None:
        await replay.aclose()
        await http.aclose()
        await redis.aclose()

    app = create_service_app(
        name="orchestrator",
        version=__version__,
        settings=settings,
        internal=False,  # the public API: its own ORCHESTRATOR_API_TOKEN
        api_token=settings.api_token or None,
        routers=[build_router(service), viewer],
        readiness=checks,
        shutdown=shutdown,
        description="Episodes: plan, act subgoal by subgoal, re-plan, score with ALFRED's metrics.",
    )
    return app
