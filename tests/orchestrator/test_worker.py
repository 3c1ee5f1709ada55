"""Workers on the Redis Stream: run, redeliver, reclaim from a killed worker process, cancel, fail."""

from __future__ import annotations

import asyncio
import os
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest
import redis.asyncio as aioredis

from robogpt_shared.contracts.episode import EpisodeState, EpisodeStatus, StepRecord
from robogpt_shared.kit.errors import Timeout, Unavailable, UpstreamError
from robogpt_shared.contracts.orchestrator import AlfredTask, CreateEpisodeRequest
from robogpt_shared.store import EpisodeStore
from robogpt_orchestrator.queue import WORKER_GROUP, ensure_group, queue_key
from robogpt_orchestrator.service import EpisodeService
from robogpt_orchestrator.worker import Worker, WorkerConfig
from tests.orchestrator.slow_runner import SlowRunner

REQ = CreateEpisodeRequest(instruction="put a mug away", task=AlfredTask(trajectory="valid_seen/pick_and_place_simple-SoapBottle-None-Cabinet-414/trial_T20190908_110131_524518"))


@pytest.fixture
async def env(redis_url):
    prefix = f"w{uuid.uuid4().hex[:8]}"
    redis = aioredis.Redis.from_url(redis_url)
    store = EpisodeStore(redis, prefix=prefix)
    await ensure_group(redis, prefix)
    yield store, EpisodeService(store, redis, idempotency_ttl_s=60), prefix
    await redis.aclose()


async def pending(store: EpisodeStore) -> int:
    return (await store.redis.xpending(queue_key(store.prefix), WORKER_GROUP))["pending"]


async def test_a_worker_runs_an_episode_once(env):
    store, service, _ = env
    state, _ = await service.create(REQ, None)
    runner = SlowRunner(steps=3, delay=0)
    worker = Worker(store, runner, WorkerConfig(consumer="a", block_ms=50))
    assert await worker.run_once()
    final = await store.get(state.episode_id)
    assert final.status is EpisodeStatus.SUCCEEDED and final.attempt == 1 and final.steps_taken == 3
    assert [r.index for r in await store.steps(state.episode_id)] == [0, 1, 2]
    assert await pending(store) == 0 and not await worker.run_once()
    # a redelivered entry of a finished episode is acknowledged, not run again
    await store.redis.xadd(queue_key(store.prefix), {"episode_id": state.episode_id})
    assert await worker.run_once() and runner.started == [state.episode_id]


async def test_runner_failure_and_cancel_are_recorded(env):
    store, service, _ = env
    failing, _ = await service.create(REQ, None)
    await Worker(store, SlowRunner(fail_at=1, delay=0), WorkerConfig(consumer="a", block_ms=50)).run_once()
    got = await store.get(failing.episode_id)
    assert got.status is EpisodeStatus.FAILED and got.failure.code == "runner_error"
    assert "arm fell off" in got.failure.message

    slow, _ = await service.create(REQ, None)
    worker = Worker(store, SlowRunner(steps=50, delay=0.02), WorkerConfig(consumer="b", block_ms=50))
    task = asyncio.create_task(worker.run_once())
    for _ in range(100):
        if (await store.get(slow.episode_id)).steps_taken >= 2:
            break
        await asyncio.sleep(0.02)
    await service.cancel(slow.episode_id)
    await task
    got = await store.get(slow.episode_id)
    assert got.status is EpisodeStatus.CANCELLED and got.steps_taken < 50 and await pending(store) == 0


async def test_parallel_workers_share_the_queue(env):
    store, service, _ = env
    ids = [(await service.create(REQ, None))[0].episode_id for _ in range(6)]
    runners = [SlowRunner(steps=2, delay=0.01) for _ in range(2)]
    workers = [Worker(store, r, WorkerConfig(consumer=f"c{i}", block_ms=50)) for i, r in enumerate(runners)]

    async def drain(w: Worker) -> None:
        while await w.run_once():
            pass

    await asyncio.gather(*(drain(w) for w in workers))
    assert sorted(runners[0].started + runners[1].started) == sorted(ids)  # each exactly once
    assert all(r.started for r in runners)
    assert [(await store.get(i)).status for i in ids] == [EpisodeStatus.SUCCEEDED] * len(ids)


async def test_killed_worker_process_episode_is_reclaimed_and_finished_once(env, redis_url):
    store, service, prefix = env
    state, _ = await service.create(REQ, None)
    script = Path(__file__).with_name("slow_runner.py")
    proc = subprocess.Popen([sys.executable, str(script), redis_url, prefix, "doomed", "800"],
                            stdout=subprocess.PIPE, text=True, env={**os.environ, "PYTHONPATH": os.getcwd()})
    try:
        deadline = time.monotonic() + 30
        while (await store.get(state.episode_id)).steps_taken < 3:
            assert time.monotonic() < deadline and proc.poll() is None, "worker process did not start"
            await asyncio.sleep(0.05)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    mid = await store.get(state.episode_id)
    assert mid.status is EpisodeStatus.RUNNING and mid.worker == "doomed" and mid.attempt == 1

    rescuer = Worker(store, SlowRunner(steps=4, delay=0), WorkerConfig(consumer="rescuer", claim_idle_ms=800,
                                                                         block_ms=100))
    deadline = time.monotonic() + 10
    while (await store.get(state.episode_id)).status is EpisodeStatus.RUNNING:
        assert time.monotonic() < deadline, "the killed worker's episode was never reclaimed"
        await rescuer.run_once()
    final = await store.get(state.episode_id)
    assert final.status is EpisodeStatus.SUCCEEDED and final.attempt == 2 and final.worker == "rescuer"
    assert final.steps_taken == 4 and len(await store.steps(state.episode_id)) == 4  # attempt 2 only
    assert await pending(store) == 0 and rescuer.processed == 1


async def test_a_stale_attempt_cannot_finish_the_episode(env):
    store, service, _ = env
    state, _ = await service.create(REQ, None)

    class Overtaken(SlowRunner):
        async def run(self, s: EpisodeState, ctx):
            def steal(x: EpisodeState) -> EpisodeState:
                x.attempt += 1  # another worker reclaimed and restarted it meanwhile
                return x

            await store.update(s.episode_id, steal)
            return await super().run(s, ctx)

    await Worker(store, Overtaken(steps=1, delay=0), WorkerConfig(consumer="slow", block_ms=50)).run_once()
    got = await store.get(state.episode_id)
    assert got.status is EpisodeStatus.RUNNING and got.attempt == 2 and got.metrics is None
    assert await pending(store) == 1  # left for the owning attempt


async def test_events_stream_over_sse_until_the_episode_ends(env, redis_url):
    import httpx

    from robogpt_orchestrator.main import create_app
    from robogpt_orchestrator.settings import OrchestratorSettings

    store, service, prefix = env
    app = create_app(OrchestratorSettings(redis_url=redis_url, redis_prefix=prefix, check_downstream=False))
    async with app.router.lifespan_context(app):
        async with httpx.AsyncClient(transport=httpx.ASGITransport(app=app), base_url="http://o") as http:
            eid = (await http.post("/episodes", json=REQ.model_dump(mode="json"))).json()["episode_id"]
            await Worker(store, SlowRunner(steps=3, delay=0), WorkerConfig(consumer="sse", block_ms=50)).run_once()
            r = await http.get(f"/episodes/{eid}/events")
            assert r.status_code == 200 and r.headers["content-type"].startswith("text/event-stream")
            events = [b for b in r.text.split("\n\n") if b.startswith("id:")]
            kinds = [e.split("\n")[1].removeprefix("event: ") for e in events]
            assert kinds == ["status", "step", "step", "step", "status"]
            assert '"succeeded"' in events[-1]
            # resume after the second event: only what came later
            second = events[1].split("\n")[0].removeprefix("id: ")
            r = await http.get(f"/episodes/{eid}/events", headers={"Last-Event-ID": second})
            assert len([b for b in r.text.split("\n\n") if b.startswith("id:")]) == 3
            r = await http.get("/episodes/nope/events")
            assert r.status_code == 404 and r.json()["error"]["code"] == "episode_not_found"


async def test_a_busy_workers_reclaimer_rescues_a_dead_workers_episode_at_once(env):
    """Worker A is in a long episode; B died holding another. A's background reclaimer takes B's
    episode over within claim_idle + claim_every, long before A's own episode ends."""
    store, service, prefix = env
    await ensure_group(store.redis, prefix)
    orphan, _ = await service.create(REQ, None)
    await store.redis.xreadgroup(WORKER_GROUP, "dead", {queue_key(prefix): ">"}, count=1)  # B took it, then died
    long_one, _ = await service.create(REQ, None)
    busy = Worker(store, SlowRunner(steps=60, delay=0.1),
                  WorkerConfig(consumer="busy", claim_idle_ms=600, claim_every_s=0.2, heartbeat_s=0.1, block_ms=100))
    stop = asyncio.Event()
    task = asyncio.create_task(busy.run_forever(stop))
    t0 = time.monotonic()
    try:
        while (await store.get(orphan.episode_id)).worker != "busy":
            assert time.monotonic() - t0 < 3, "the orphan waited for the busy worker's own episode"
            await asyncio.sleep(0.05)
        assert (await store.get(long_one.episode_id)).status is EpisodeStatus.RUNNING  # still on its own
        for episode in (long_one, orphan):  # both run to the end (the orphan started up to 3 s later)
            while (await store.get(episode.episode_id)).status is not EpisodeStatus.SUCCEEDED:
                assert time.monotonic() - t0 < 30
                await asyncio.sleep(0.1)
    finally:
        stop.set()
        await asyncio.wait_for(task, 20)
    assert await pending(store) == 0


async def test_event_streams_expire_and_the_queue_keeps_only_what_is_pending_or_recent(env):
    store, service, prefix = env
    from robogpt_orchestrator.events import events_key
    from robogpt_orchestrator.queue import trim_queue

    await ensure_group(store.redis, prefix)
    done, _ = await service.create(REQ, None)
    await Worker(store, SlowRunner(steps=2, delay=0), WorkerConfig(consumer="w", block_ms=50)).run_once()
    ttl = await store.redis.ttl(events_key(prefix, done.episode_id))
    assert 0 < ttl <= store.ttl_s
    waiting, _ = await service.create(REQ, None)
    await store.redis.xreadgroup(WORKER_GROUP, "holder", {queue_key(prefix): ">"}, count=1)  # pending
    assert await store.redis.xlen(queue_key(prefix)) == 2
    assert await trim_queue(store.redis, prefix, keep_ms=3_600_000) == 0  # all recent: kept
    await asyncio.sleep(0.01)
    assert await trim_queue(store.redis, prefix, keep_ms=0) == 1  # the acked one goes, the pending stays
    entries = await store.redis.xrange(queue_key(prefix))
    assert [e[1][b"episode_id"].decode() for e in entries] == [waiting.episode_id]


class FlakyRunner(SlowRunner):
    """Its first `flaky` starts meet a service that is briefly unavailable (`error`) at step 1."""

    def __init__(self, flaky: int, error: Exception) -> None:
        super().__init__(steps=3, delay=0)
        self.flaky, self.error = flaky, error

    async def run(self, state: EpisodeState, ctx):
        if len(self.started) < self.flaky:
            self.started.append(state.episode_id)
            await ctx.record_step(StepRecord(index=0, action="MoveAhead", success=True))
            raise self.error
        return await super().run(state, ctx)


async def test_a_briefly_unavailable_service_starts_the_episode_again(env):
    store, service, _ = env
    state, _ = await service.create(REQ, None)
    runner = FlakyRunner(flaky=1, error=Unavailable("redis is unreachable; retry shortly"))
    worker = Worker(store, runner, WorkerConfig(consumer="a", block_ms=50, transient_backoff_s=0.01))
    assert await worker.run_once()
    final = await store.get(state.episode_id)
    assert final.status is EpisodeStatus.SUCCEEDED and final.attempt == 2 and final.failure is None
    assert [r.index for r in await store.steps(state.episode_id)] == [0, 1, 2]  # the second attempt's, afresh
    assert await pending(store) == 0 and worker.processed == 1


@pytest.mark.parametrize("error", [Unavailable("perception unreachable"), Timeout("simulator timed out")],
                         ids=["unavailable", "timeout"])
async def test_a_service_that_stays_unavailable_fails_the_episode_after_the_retries(env, error):
    store, service, _ = env
    state, _ = await service.create(REQ, None)
    runner = FlakyRunner(flaky=10, error=error)
    worker = Worker(store, runner, WorkerConfig(consumer="a", block_ms=50, transient_retries=2,
                                                transient_backoff_s=0.01))
    assert await worker.run_once()
    final = await store.get(state.episode_id)
    assert final.status is EpisodeStatus.FAILED and final.attempt == 3 and len(runner.started) == 3
    assert final.failure.code == error.code and final.failure.message == error.message
    assert await pending(store) == 0


async def test_a_service_error_that_is_not_transient_fails_at_once(env):
    store, service, _ = env
    state, _ = await service.create(REQ, None)
    runner = FlakyRunner(flaky=10, error=UpstreamError("the planner answered outside its contract"))
    assert await Worker(store, runner, WorkerConfig(consumer="a", block_ms=50)).run_once()
    final = await store.get(state.episode_id)
    assert final.status is EpisodeStatus.FAILED and final.attempt == 1 and final.failure.code == "upstream_error"
