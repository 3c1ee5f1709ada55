"""What the downstream services serve, asked over HTTP and cached: the planner's backends and the
perception service's one backend. The episodes API refuses at the door what they cannot run, and
the worker checks again before it runs an episode."""

from __future__ import annotations

import time
from collections.abc import Awaitable, Callable
from typing import Any, TypeVar

from robogpt_shared.clients.perception import PerceptionClient
from robogpt_shared.clients.planner import PlannerClient
from robogpt_shared.kit.errors import ServiceError

T = TypeVar("T")


def cached(fetch: Callable[[], Awaitable[T]], *, ttl_s: float = 30.0) -> Callable[[], Awaitable[T | None]]:
    """`fetch()`'s answer, asked again after `ttl_s`; None while it fails with a ServiceError (a
    downstream outage does not close the door)."""
    cache: dict[str, Any] = {"at": float("-inf"), "value": None}

    async def get() -> T | None:
        now = time.monotonic()
        if now - cache["at"] > ttl_s:
            try:
                cache["value"] = await fetch()
            except ServiceError:
                cache["value"] = None
            cache["at"] = now
        return cache["value"]

    return get


def planner_backends(url: str, *, ttl_s: float = 30.0, timeout: float = 2.0
                     ) -> Callable[[], Awaitable[tuple[str, ...] | None]]:
    """The planner's registered backend names (GET /backends, in its order), cached."""
    async def fetch() -> tuple[str, ...]:
        async with PlannerClient(url, timeout=timeout, retries=0) as client:
            return tuple(b.name for b in (await client.backends()).backends)

    return cached(fetch, ttl_s=ttl_s)


def perception_backend(url: str, *, ttl_s: float = 30.0, timeout: float = 2.0) -> Callable[[], Awaitable[str | None]]:
    """The backend the perception service serves (GET /backends `active`), cached."""
    async def fetch() -> str:
        async with PerceptionClient(url, timeout=timeout, retries=0) as client:
            return (await client.backends()).active

    return cached(fetch, ttl_s=ttl_s)
