"""The episode queue: a Redis Stream read by the `workers` consumer group."""

from __future__ import annotations

import time

import redis.asyncio as aioredis
from redis.exceptions import ResponseError

WORKER_GROUP = "workers"


def queue_key(prefix: str) -> str:
    return f"{prefix}:episodes:queue"


async def ensure_group(redis: aioredis.Redis, prefix: str) -> None:
    """Create the stream and its consumer group once; a second call is a no-op."""
    try:
        await redis.xgroup_create(queue_key(prefix), WORKER_GROUP, id="0", mkstream=True)
    except ResponseError as exc:
        if "BUSYGROUP" not in str(exc):
            raise


async def trim_queue(redis: aioredis.Redis, prefix: str, *, keep_ms: int) -> int:
    """Drops the entries that are both acknowledged and older than `keep_ms` (XTRIM MINID below the
    oldest pending entry and the recent window); how many went."""
    key = queue_key(prefix)
    floor = int(time.time() * 1000) - keep_ms
    pending = await redis.xpending(key, WORKER_GROUP)
    if pending and pending.get("pending"):
        oldest = pending["min"].decode() if isinstance(pending["min"], bytes) else pending["min"]
        floor = min(floor, int(oldest.split("-")[0]))
    return await redis.xtrim(key, minid=f"{floor}-0", approximate=False)
