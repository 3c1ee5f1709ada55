"""Progress events of an episode: a capped Redis Stream per episode, read by the SSE route.

Every event refreshes the stream's expiry to `ttl_s` (the episode record's own retention,
ORCHESTRATOR_EPISODE_TTL_S), so a stream lives that long after the episode's last event."""

from __future__ import annotations

import json
from collections.abc import AsyncIterator
from typing import Any

import redis.asyncio as aioredis

MAX_EVENTS = 5000


def events_key(prefix: str, episode_id: str) -> str:
    return f"{prefix}:episode:{episode_id}:events"


async def publish(redis: aioredis.Redis, prefix: str, episode_id: str, kind: str, data: dict[str, Any], *,
                  ttl_s: int) -> str:
    key = events_key(prefix, episode_id)
    async with redis.pipeline(transaction=True) as pipe:
        pipe.xadd(key, {"kind": kind, "data": json.dumps(data, default=str)}, maxlen=MAX_EVENTS, approximate=True)
        pipe.expire(key, ttl_s)
        event_id, _ = await pipe.execute()
    return event_id.decode() if isinstance(event_id, bytes) else event_id


async def follow(
    redis: aioredis.Redis, prefix: str, episode_id: str, *, after: str = "0-0", block_ms: int = 1000,
) -> AsyncIterator[tuple[str, str, dict[str, Any]] | None]:
    """Yield (id, kind, data) as events arrive; None after each quiet `block_ms` (a keep-alive tick)."""
    key = events_key(prefix, episode_id)
    last = after
    while True:
        batch = await redis.xread({key: last}, count=100, block=block_ms)
        if not batch:
            yield None
            continue
        for raw_id, fields in batch[0][1]:
            last = raw_id.decode()
            yield last, fields[b"kind"].decode(), json.loads(fields[b"data"])
