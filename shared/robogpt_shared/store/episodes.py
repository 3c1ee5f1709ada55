"""Episode state and step records in Redis (redis-py asyncio).

Keys, under a prefix (default `robogpt`):
    {p}:episode:{id}          the EpisodeState JSON
    {p}:episode:{id}:steps    a list of StepRecord JSON, in order
    {p}:episodes              a sorted set of ids scored by creation time (for paging)

Updates are optimistic: `update(id, change)` WATCHes the key, applies `change` to the state it read
and writes it back with `revision + 1` in a MULTI; if another writer got in between, it reads again
and re-applies `change`. So two concurrent writers never lose each other's update. Every write
refreshes the TTL.
"""

from __future__ import annotations

import asyncio
import random
from collections.abc import Callable
from datetime import datetime

import redis.asyncio as aioredis
from pydantic import ValidationError
from redis.exceptions import WatchError

from robogpt_shared.contracts.episode import (
    EPISODE_SCHEMA_VERSION,
    EpisodeConflict,
    EpisodeNotFound,
    EpisodeState,
    StepRecord,
    StoreSchemaMismatch,
    utcnow,
)

DEFAULT_TTL_S = 7 * 24 * 3600


Change = Callable[[EpisodeState], EpisodeState | None]


class EpisodeStore:
    def __init__(
        self, redis: aioredis.Redis, *, prefix: str = "robogpt", ttl_s: int = DEFAULT_TTL_S,
        max_retries: int = 200,
    ) -> None:
        self.redis = redis
        self.prefix = prefix
        self.ttl_s = ttl_s
        self.max_retries = max_retries

    @classmethod
    def from_url(cls, url: str, **kwargs) -> EpisodeStore:
        return cls(aioredis.Redis.from_url(url), **kwargs)

    async def aclose(self) -> None:
        await self.redis.aclose()

    async def ping(self) -> None:
        await self.redis.ping()

    def _key(self, episode_id: str) -> str:
        return f"{self.prefix}:episode:{episode_id}"

    def _steps_key(self, episode_id: str) -> str:
        return f"{self.prefix}:episode:{episode_id}:steps"

    @property
    def _index_key(self) -> str:
        return f"{self.prefix}:episodes"

    def _decode(self, episode_id: str, raw: bytes) -> EpisodeState:
        try:
            return EpisodeState.model_validate_json(raw)
        except ValidationError as exc:
            raise StoreSchemaMismatch(
                f"stored episode {episode_id} does not match schema v{EPISODE_SCHEMA_VERSION}",
                detail=exc.errors(include_url=False, include_context=False),
            ) from exc

    async def create(self, state: EpisodeState) -> EpisodeState:
        """Store a new episode; EpisodeConflict if the id exists."""
        key = self._key(state.episode_id)
        async with self.redis.pipeline(transaction=True) as pipe:
            pipe.set(key, state.model_dump_json(), nx=True, ex=self.ttl_s)
            pipe.zadd(self._index_key, {state.episode_id: state.created_at.timestamp()})
            created, _ = await pipe.execute()
        if not created:
            await self.redis.zadd(self._index_key, {state.episode_id: state.created_at.timestamp()}, xx=True)
            raise EpisodeConflict(f"episode {state.episode_id} exists")
        return state

    async def get(self, episode_id: str) -> EpisodeState:
        raw = await self.redis.get(self._key(episode_id))
        if raw is None:
            raise EpisodeNotFound(f"no episode {episode_id}")
        return self._decode(episode_id, raw)

    async def update(self, episode_id: str, change: Change) -> EpisodeState:
        """Apply `change` atomically; it gets a copy of the current state and returns the new one.

        `change` may be called more than once (on contention) and must not have side effects.
        """
        key = self._key(episode_id)
        for attempt in range(self.max_retries):
            if attempt:
                await asyncio.sleep(random.uniform(0, 0.001 * min(attempt, 20)))  # jitter under contention
            async with self.redis.pipeline(transaction=True) as pipe:
                try:
                    await pipe.watch(key)
                    raw = await pipe.get(key)
                    if raw is None:
                        raise EpisodeNotFound(f"no episode {episode_id}")
                    current = self._decode(episode_id, raw)
                    proposed = change(current.model_copy(deep=True))
                    new = (proposed or current).model_copy(
                        update={"revision": current.revision + 1, "updated_at": utcnow()}
                    )
                    EpisodeState.model_validate(new.model_dump())  # a change may not break the contract
                    pipe.multi()
                    pipe.set(key, new.model_dump_json(), ex=self.ttl_s)
                    pipe.expire(self._steps_key(episode_id), self.ttl_s)
                    await pipe.execute()
                    return new
                except WatchError:
                    continue
        raise EpisodeConflict(f"episode {episode_id}: too much contention ({self.max_retries} retries)")

    async def append_step(self, episode_id: str, record: StepRecord) -> int:
        """Append a step record; returns the number of records. EpisodeNotFound if no episode."""
        if not await self.redis.exists(self._key(episode_id)):
            raise EpisodeNotFound(f"no episode {episode_id}")
        async with self.redis.pipeline(transaction=True) as pipe:
            pipe.rpush(self._steps_key(episode_id), record.model_dump_json())
            pipe.expire(self._steps_key(episode_id), self.ttl_s)
            count, _ = await pipe.execute()
        return int(count)

    async def steps(self, episode_id: str, start: int = 0, stop: int = -1) -> list[StepRecord]:
        raws = await self.redis.lrange(self._steps_key(episode_id), start, stop)
        return [StepRecord.model_validate_json(r) for r in raws]

    async def count_steps(self, episode_id: str) -> int:
        return int(await self.redis.llen(self._steps_key(episode_id)))

    async def clear_steps(self, episode_id: str) -> None:
        """Drops the step records (a restarted attempt records afresh)."""
        await self.redis.delete(self._steps_key(episode_id))

    async def list(self, *, before: datetime | None = None, limit: int = 50) -> list[EpisodeState]:
        """Newest first; `before` pages back from a creation time. Expired ids are dropped lazily."""
        high = f"({before.timestamp()}" if before else "+inf"
        ids = await self.redis.zrevrangebyscore(self._index_key, high, "-inf", start=0, num=limit)
        if not ids:
            return []
        raws = await self.redis.mget([self._key(i.decode()) for i in ids])
        out, gone = [], []
        for episode_id, raw in zip(ids, raws, strict=True):
            if raw is None:
                gone.append(episode_id)
            else:
                out.append(self._decode(episode_id.decode(), raw))
        if gone:
            await self.redis.zrem(self._index_key, *gone)
        return out

    async def delete(self, episode_id: str) -> bool:
        async with self.redis.pipeline(transaction=True) as pipe:
            pipe.delete(self._key(episode_id), self._steps_key(episode_id))
            pipe.zrem(self._index_key, episode_id)
            deleted, _ = await pipe.execute()
        return bool(deleted)
