"""One lifecycle for everything the agent talks to, over HTTP or in process.

`warmup()` loads what the first call would otherwise wait for (models, caches; idempotent),
`ready()` says whether a call would be served now, `aclose()` lets go of what it holds. The typed
HTTP clients (kit.client.ServiceClient) and every service's `inprocess.py` adapter implement it.
"""

from __future__ import annotations

import asyncio
from typing import Protocol, Self, runtime_checkable


@runtime_checkable
class Lifecycle(Protocol):
    async def warmup(self) -> None: ...

    async def ready(self) -> bool: ...

    async def aclose(self) -> None: ...


class InProcessAdapter:
    """The lifecycle every service's `inprocess.py` adapter shares: an async context manager whose
    `warmup()` runs `_warm()` once (later and concurrent calls wait for that one), and whose
    `aclose()` runs `_close()` once. Subclasses override the two hooks and `ready()` as they need."""

    _warming: asyncio.Future[None] | None = None
    _closed: bool = False

    async def __aenter__(self) -> Self:
        return self

    async def __aexit__(self, *exc: object) -> None:
        await self.aclose()

    async def warmup(self) -> None:
        if self._warming is None:
            self._warming = asyncio.ensure_future(self._warm())
        await asyncio.shield(self._warming)

    @property
    def _is_warm(self) -> bool:
        return self._warming is not None and self._warming.done() and self._warming.exception() is None

    async def ready(self) -> bool:
        return True

    async def aclose(self) -> None:
        if not self._closed:
            self._closed = True
            await self._close()

    async def _warm(self) -> None:
        """What the first call would otherwise wait for (nothing, by default)."""

    async def _close(self) -> None:
        """What this adapter holds (nothing, by default; a service it was given is its owner's)."""
