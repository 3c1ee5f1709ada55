"""The episode queue: a Redis Stream read by the `workers` consumer group."""

from __future__ import annotations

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
