"""Episode workers: consumers of the `workers` group on the episode queue (a Redis Stream).

Each worker reads new entries with XREADGROUP and, before that, reclaims entries whose consumer
went quiet for `claim_idle_ms` (XAUTOCLAIM): a worker killed mid-episode leaves its entry pending,
and another worker takes it over and runs the episode again from the start. While it runs an
episode, a worker heartbeats by re-claiming its own entry (XCLAIM resets the idle time), so a live
worker's episode is never taken.

No episode is lost (an entry is acknowledged only after the episode's final state is written) or
counted twice: each start increments `attempt`, the fencing token; a write from an older attempt is
refused (`Superseded`), so only the attempt that owns the episode can finish it.
"""

from __future__ import annotations

import asyncio
import logging
import os
import socket
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import redis.asyncio as aioredis
from redis.exceptions import ConnectionError as RedisConnectionError
from redis.exceptions import TimeoutError as RedisTimeoutError

from robogpt_shared.contracts.episode import EpisodeFailure, EpisodeNotFound, EpisodeState, EpisodeStatus, StepRecord
from robogpt_shared.kit.errors import ServiceError, Timeout, Unavailable
from robogpt_shared.store import EpisodeStore
from robogpt_orchestrator.events import publish
from robogpt_orchestrator.queue import WORKER_GROUP, ensure_group, queue_key, trim_queue

log = logging.getLogger("robogpt.worker")


class Superseded(Exception):
    """Another attempt owns the episode now; this one must stop without writing."""


class Cancelled(Exception):
    """The episode was cancelled while it ran."""


class RunContext:
    """What a runner may do to its episode: fenced updates, step records, events."""

    def __init__(self, store: EpisodeStore, redis: aioredis.Redis, episode_id: str, attempt: int) -> None:
        self.store = store
        self.redis = redis
        self.episode_id = episode_id
        self.attempt = attempt

    async def update(self, change: Callable[[EpisodeState], EpisodeState | None]) -> EpisodeState:
        def fenced(state: EpisodeState) -> EpisodeState | None:
            if state.attempt != self.attempt:
                raise Superseded(f"episode {self.episode_id}: attempt {state.attempt} owns it, not {self.attempt}")
            if state.status is EpisodeStatus.CANCELLED:
                raise Cancelled(self.episode_id)
            return change(state)

        return await self.store.update(self.episode_id, fenced)

    async def record_step(self, record: StepRecord) -> None:
        await self.store.append_step(self.episode_id, record)
        await self.event("step", record.model_dump(mode="json"))

    async def event(self, kind: str, data: dict[str, Any]) -> None:
        await publish(self.redis, self.store.prefix, self.episode_id, kind, data, ttl_s=self.store.ttl_s)

    async def check_cancelled(self) -> None:
        state = await self.store.get(self.episode_id)
        if state.attempt != self.attempt:
            raise Superseded(self.episode_id)
        if state.status is EpisodeStatus.CANCELLED:
            raise Cancelled(self.episode_id)


class EpisodeRunner(Protocol):
    """Runs one episode to its end and returns its final state (status and metrics set)."""

    async def run(self, state: EpisodeState, ctx: RunContext) -> EpisodeState: ...


@dataclass
class WorkerConfig:
    """`claim_idle_ms`: an entry whose worker has not claimed it (heartbeat) for this long is taken
    over; `claim_every_s`: how often the background reclaimer looks, busy or not; `keep_ms`: how
    long acknowledged queue entries are kept before they are trimmed; `transient_retries`: how many
    times an episode starts again (a new attempt, after `transient_backoff_s`, doubling) when a
    service was briefly unavailable (503, 504, unreachable) before it fails with that error."""

    consumer: str = ""
    claim_idle_ms: int = 10_000
    heartbeat_s: float = 2.0
    block_ms: int = 1000
    claim_every_s: float = 2.0
    keep_ms: int = 3_600_000
    transient_retries: int = 2
    transient_backoff_s: float = 1.0

    def __post_init__(self) -> None:
        self.consumer = self.consumer or f"{socket.gethostname()}-{os.getpid()}"


class Worker:
    def __init__(
        self, store: EpisodeStore, runner: EpisodeRunner, config: WorkerConfig | None = None
    ) -> None:
        self.store = store
        self.redis = store.redis
        self.runner = runner
        self.config = config or WorkerConfig()
        self.queue = queue_key(store.prefix)
        self.processed = 0

    async def run_forever(self, stop: asyncio.Event) -> None:
        """Reads the queue; beside it, a reclaimer takes over a dead worker's episode within about
        claim_idle_ms + claim_every_s, even while this worker is busy with its own."""
        await ensure_group(self.redis, self.store.prefix)
        log.info("worker started", extra={"fields": {"consumer": self.config.consumer}})
        reclaimer = asyncio.create_task(self._reclaim_forever(stop))
        try:
            while not stop.is_set():
                if reclaimer.done():
                    reclaimer.result()  # Redis went away: surface it to the caller, which waits and resumes
                entry = await self._read()
                if entry is not None:
                    await self._process(*entry)
        finally:
            reclaimer.cancel()
            await asyncio.gather(reclaimer, return_exceptions=True)

    async def _reclaim_forever(self, stop: asyncio.Event) -> None:
        running: set[asyncio.Task] = set()
        last_trim = 0.0
        try:
            while not stop.is_set():
                entry = await self._reclaim()
                if entry is not None:
                    task = asyncio.create_task(self._process(*entry))
                    running.add(task)
                    task.add_done_callback(running.discard)
                    continue
                if time.monotonic() - last_trim > 60:
                    last_trim = time.monotonic()
                    await trim_queue(self.redis, self.store.prefix, keep_ms=self.config.keep_ms)
                await asyncio.sleep(self.config.claim_every_s)
        finally:
            await asyncio.gather(*running, return_exceptions=True)

    async def run_once(self) -> bool:
        """Process one entry (a reclaimed one first); False if none came within `block_ms`."""
        entry = await self._reclaim() or await self._read()
        if entry is None:
            return False
        msg_id, episode_id = entry
        await self._process(msg_id, episode_id)
        return True

    async def _reclaim(self) -> tuple[str, str] | None:
        _, claimed, *_ = await self.redis.xautoclaim(
            self.queue, WORKER_GROUP, self.config.consumer, min_idle_time=self.config.claim_idle_ms,
            start_id="0-0", count=1,
        )
        if not claimed:
            return None
        msg_id, fields = claimed[0]
        log.info("reclaimed", extra={"fields": {"entry": msg_id.decode()}})
        return msg_id.decode(), fields[b"episode_id"].decode()

    async def _read(self) -> tuple[str, str] | None:
        batch = await self.redis.xreadgroup(
            WORKER_GROUP, self.config.consumer, {self.queue: ">"}, count=1, block=self.config.block_ms
        )
        if not batch:
            return None
        msg_id, fields = batch[0][1][0]
        return msg_id.decode(), fields[b"episode_id"].decode()

    async def _ack(self, msg_id: str) -> None:
        await self.redis.xack(self.queue, WORKER_GROUP, msg_id)

    async def _heartbeat(self, msg_id: str) -> None:
        while True:
            await asyncio.sleep(self.config.heartbeat_s)
            await self.redis.xclaim(self.queue, WORKER_GROUP, self.config.consumer, 0, [msg_id], justid=True)

    async def _process(self, msg_id: str, episode_id: str) -> None:
        try:
            state = await self.store.get(episode_id)
        except EpisodeNotFound:
            await self._ack(msg_id)  # expired or deleted: nothing to run
            return
        if state.status.finished:
            await self._ack(msg_id)  # finished before (a redelivery): counted once
            return
        heartbeat = asyncio.create_task(self._heartbeat(msg_id))
        try:
            for retry in range(self.config.transient_retries + 1):
                outcome = await self._attempt(episode_id, last=retry == self.config.transient_retries)
                if outcome == "superseded":
                    return  # the owning attempt acks
                if outcome != "transient":
                    break
                await asyncio.sleep(self.config.transient_backoff_s * 2**retry)
        finally:
            heartbeat.cancel()
        await self._ack(msg_id)
        self.processed += 1

    async def _attempt(self, episode_id: str, *, last: bool) -> str:
        """One start of the episode, run to its end: "done" (finished, failed or cancelled, or not
        runnable), "superseded", or "transient" when a service was briefly unavailable (a 503 or
        504, or unreachable) and `last` is False: then the episode starts again, as a new attempt."""

        def start(s: EpisodeState) -> EpisodeState:
            if s.status.finished:
                return s
            s.status = EpisodeStatus.RUNNING
            s.worker = self.config.consumer
            s.attempt += 1
            s.step_index = s.steps_taken = s.failed_actions = 0
            s.replans, s.metrics, s.failure = [], None, None
            return s

        state = await self.store.update(episode_id, start)
        if state.status is not EpisodeStatus.RUNNING:
            return "done"
        await self.store.clear_steps(episode_id)  # a restart records afresh
        ctx = RunContext(self.store, self.redis, episode_id, state.attempt)
        await ctx.event("status", {"status": "running", "attempt": state.attempt, "worker": self.config.consumer})
        try:
            final = await self.runner.run(state, ctx)
            final_status = final.status if final.status.finished else EpisodeStatus.FAILED

            def finish(s: EpisodeState) -> EpisodeState:
                return final.model_copy(update={"status": final_status, "revision": s.revision,
                                                "attempt": s.attempt, "created_at": s.created_at})

            done = await ctx.update(finish)
            await ctx.event("status", {"status": done.status.value, "metrics": done.metrics and
                                       done.metrics.model_dump(mode="json")})
        except Superseded:
            log.warning("superseded", extra={"fields": {"episode_id": episode_id}})
            return "superseded"
        except Cancelled:
            await ctx.event("status", {"status": "cancelled"})
        except (RedisConnectionError, RedisTimeoutError):
            raise  # Redis went away: the entry stays pending and is reclaimed once it is back, never failed
        except Exception as exc:  # a runner bug or a downstream failure: the episode fails clearly
            if isinstance(exc, Unavailable | Timeout) and not last:
                log.warning("a service was unavailable: the episode starts again",
                            extra={"fields": {"episode_id": episode_id, "attempt": state.attempt, "code": exc.code,
                                              "error": exc.message}})
                return "transient"
            code = exc.code if isinstance(exc, ServiceError) else "runner_error"
            message = exc.message if isinstance(exc, ServiceError) else f"{type(exc).__name__}: {exc}"
            log.exception("episode failed", extra={"fields": {"episode_id": episode_id}})

            def fail(s: EpisodeState) -> EpisodeState:
                s.status = EpisodeStatus.FAILED
                s.failure = EpisodeFailure(code=code, message=message[:1000])
                return s

            try:
                await ctx.update(fail)
                await ctx.event("status", {"status": "failed", "failure": {"code": code, "message": message}})
            except (Superseded, Cancelled):
                pass
        return "done"
