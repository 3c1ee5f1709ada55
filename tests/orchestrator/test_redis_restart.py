"""Redis restarted while a worker runs an episode: the worker waits, the episode is reclaimed and
finished once, nothing is lost (Redis keeps the stream in its append-only file)."""

from __future__ import annotations

import asyncio
import uuid

import redis.asyncio as aioredis

from robogpt_shared.contracts.episode import EpisodeStatus
from robogpt_shared.contracts.orchestrator import AlfredTask, CreateEpisodeRequest
from robogpt_shared.redis_server import EmbeddedRedis
from robogpt_shared.store import EpisodeStore
from robogpt_orchestrator.queue import ensure_group
from robogpt_orchestrator.service import EpisodeService
from robogpt_orchestrator.settings import OrchestratorSettings
from robogpt_orchestrator.workerd import run_worker
from tests.orchestrator.slow_runner import SlowRunner


async def test_an_episode_survives_a_redis_restart(tmp_path):
    server = EmbeddedRedis(data_dir=tmp_path / "redis", appendonly=True).start()
    prefix = f"rr{uuid.uuid4().hex[:6]}"
    try:
        redis = aioredis.Redis.from_url(server.url)
        store = EpisodeStore(redis, prefix=prefix)
        await ensure_group(redis, prefix)
        state, _ = await EpisodeService(store, redis, idempotency_ttl_s=60).create(
            CreateEpisodeRequest(instruction="go", task=AlfredTask(trajectory="valid_seen/pick_and_place_simple-SoapBottle-None-Cabinet-414/trial_T20190908_110131_524518")), None)
        await redis.aclose()
        stop = asyncio.Event()
        runner = SlowRunner(steps=30, delay=0.05)
        worker = asyncio.create_task(run_worker(
            stop, consumer="w1", claim_idle_ms=500, heartbeat_s=0.1,
            settings=OrchestratorSettings(redis_url=server.url, redis_prefix=prefix), runner=runner))
        await asyncio.sleep(0.6)  # mid-episode
        await asyncio.to_thread(server.stop)
        await asyncio.sleep(0.5)
        await asyncio.to_thread(server.start)
        redis = aioredis.Redis.from_url(server.url)
        store = EpisodeStore(redis, prefix=prefix)
        for _ in range(150):
            final = await store.get(state.episode_id)
            if final.status.finished:
                break
            await asyncio.sleep(0.1)
        stop.set()
        await asyncio.wait_for(worker, 5)
        assert final.status is EpisodeStatus.SUCCEEDED and final.steps_taken == 30
        assert final.attempt >= 2  # run again from the start after the restart
        await redis.aclose()
    finally:
        server.stop()
