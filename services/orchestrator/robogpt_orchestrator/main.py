"""`create_app(settings)`: the orchestrator's FastAPI app (run with `uvicorn --factory`)."""

from __future__ import annotations

import secrets
import time

import httpx
import redis.asyncio as aioredis
from fastapi import FastAPI, Request
from fastapi.responses import JSONResponse

from robogpt_shared.clients.planner import PlannerClient
from robogpt_shared.clients.simulator import SimulatorClient
from robogpt_shared.kit.errors import ServiceError
from robogpt_shared.kit.app import create_service_app
from robogpt_shared.kit.health import ReadinessCheck
from robogpt_shared.store import EpisodeStore
from robogpt_orchestrator import __version__
from robogpt_orchestrator.api import build_router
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


def planner_backends(url: str, *, ttl_s: float = 30.0, timeout: float = 2.0):
    """The planner's registered backend names (GET /backends), cached for `ttl_s`; None while the
    planner cannot be asked (a planner outage does not close the door)."""
    cache: dict[str, object] = {"at": float("-inf"), "names": None}

    async def known() -> set[str] | None:
        now = time.monotonic()
        if now - cache["at"] > ttl_s:
            try:
                async with PlannerClient(url, timeout=timeout, retries=0) as client:
                    cache["names"] = {b.name for b in (await client.backends()).backends}
            except ServiceError:
                cache["names"] = None
            cache["at"] = now
        return cache["names"]

    return known


def create_app(settings: OrchestratorSettings | None = None, *, replay_simulator=None) -> FastAPI:
    """`replay_simulator`: the simulator client the viewer replays episodes on (default: the
    simulator service at `simulator_url`; tests pass the in-process client)."""
    settings = settings or OrchestratorSettings()
    redis = aioredis.Redis.from_url(settings.redis_url)
    store = EpisodeStore(redis, prefix=settings.redis_prefix, ttl_s=settings.episode_ttl_s)
    service = EpisodeService(store, redis, idempotency_ttl_s=settings.idempotency_ttl_s,
                             data_dirs=list(settings.data_dirs),
                             planner_backends=planner_backends(settings.planner_url))
    http = httpx.AsyncClient(timeout=1.5)
    group_ready = {"done": False}

    def simulator_client():
        return replay_simulator or SimulatorClient(settings.simulator_url, timeout=settings.downstream_timeout_s,
                                                   retries=settings.downstream_retries)

    replay = ReplayCache(simulator_client, max_sessions=settings.viewer_replay_sessions,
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
        if replay_simulator is None and replay._simulator is not None:
            await replay._simulator.aclose()
        await http.aclose()
        await redis.aclose()

    app = create_service_app(
        name="orchestrator",
        version=__version__,
        settings=settings,
        internal=False,  # the public API: its own ORCHESTRATOR_API_TOKEN (require_token)
        routers=[build_router(service), viewer],
        readiness=checks,
        shutdown=shutdown,
        description="Episodes: plan, act subgoal by subgoal, re-plan, score with ALFRED's metrics.",
    )
    if settings.api_token:
        require_token(app, settings.api_token)
    return app


OPEN_PATHS = frozenset({"/livez", "/readyz"})


def require_token(app: FastAPI, token: str) -> None:
    """Every route but the health checks needs `Authorization: Bearer <token>` (or `X-API-Token`)."""
    expected = token.encode()

    @app.middleware("http")
    async def check_token(request: Request, call_next):
        if request.url.path not in OPEN_PATHS:
            auth = request.headers.get("authorization", "")
            given = auth[7:] if auth.lower().startswith("bearer ") else request.headers.get("x-api-token", "")
            if not secrets.compare_digest(given.encode(), expected):
                rid = request.headers.get("x-request-id")
                return JSONResponse(status_code=401, headers={"WWW-Authenticate": "Bearer"}, content={"error": {
                    "code": "unauthorized", "message": "a valid API token is required", "detail": None,
                    "request_id": rid}})
        return await call_next(request)
