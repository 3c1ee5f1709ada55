"""The worker process: a Worker on the episode queue running the agent over HTTP clients."""

from __future__ import annotations

import asyncio
import logging

import redis.asyncio as aioredis
from redis.exceptions import ConnectionError as RedisConnectionError
from redis.exceptions import TimeoutError as RedisTimeoutError

from robogpt_shared.store import EpisodeStore
from robogpt_orchestrator.agent.downstream import Downstream, http_downstream
from robogpt_orchestrator.backends import cached
from robogpt_orchestrator.runner import AgentRunner
from robogpt_orchestrator.service import check_perception
from robogpt_orchestrator.settings import OrchestratorSettings
from robogpt_orchestrator.worker import Worker, WorkerConfig

log = logging.getLogger("robogpt.worker")


def build_runner(settings: OrchestratorSettings) -> tuple[AgentRunner, Downstream]:
    downstream = http_downstream(simulator_url=settings.simulator_url, perception_url=settings.perception_url,
                                 planner_url=settings.planner_url, replan_url=settings.replan_url,
                                 timeout=settings.downstream_timeout_s, retries=settings.downstream_retries)

    async def active() -> str:
        return (await downstream.perception.backends()).active

    served = cached(active)

    async def downstream_for(perception_backend: str) -> Downstream:
        # the perception service serves one backend, its own setting (PERCEPTION_BACKEND): run on it or refuse
        check_perception(perception_backend, await served())
        return downstream

    return AgentRunner(downstream_for, data_dirs=list(settings.data_dirs)), downstream


async def run_worker(stop: asyncio.Event, *, consumer: str = "", claim_idle_ms: int = 10_000,
                     heartbeat_s: float = 2.0, settings: OrchestratorSettings | None = None,
                     runner=None) -> None:
    settings = settings or OrchestratorSettings()
    redis = aioredis.Redis.from_url(settings.redis_url)
    store = EpisodeStore(redis, prefix=settings.redis_prefix, ttl_s=settings.episode_ttl_s)
    downstream = None
    if runner is None:
        runner, downstream = build_runner(settings)
    worker = Worker(store, runner, WorkerConfig(consumer=consumer, claim_idle_ms=claim_idle_ms,
                                                heartbeat_s=heartbeat_s))
    await _resilient(worker, stop, redis, downstream)


async def _resilient(worker: Worker, stop: asyncio.Event, redis, downstream) -> None:
    try:
        while not stop.is_set():
            try:
                await worker.run_forever(stop)
            except (OSError, RedisConnectionError, RedisTimeoutError) as exc:  # Redis restarted: wait, resume
                log.warning("redis unavailable, retrying", extra={"fields": {"error": str(exc)[:200]}})
                await asyncio.sleep(1.0)
    finally:
        if downstream is not None:
            await downstream.aclose()
        await redis.aclose()
