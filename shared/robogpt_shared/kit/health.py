"""Readiness: named async checks that raise (or return False) while a dependency is not ready."""

from __future__ import annotations

import asyncio
from collections.abc import Awaitable, Callable
from dataclasses import dataclass
from typing import Any

CheckFn = Callable[[], Awaitable[Any]]


@dataclass(frozen=True)
class ReadinessCheck:
    name: str
    check: CheckFn
    timeout: float = 2.0


class StartupTask:
    """Work the app does once after start (load a model, warm a cache); readiness waits for it.

    `/livez` answers while it runs; `/readyz` reports `starting`, then `ok`, or the error it raised.
    """

    def __init__(self, name: str, fn: Callable[[], Awaitable[None]]) -> None:
        self.name = name
        self._fn = fn
        self._task: asyncio.Task[None] | None = None

    def start(self) -> None:
        self._task = asyncio.create_task(self._fn(), name=f"startup:{self.name}")

    async def cancel(self) -> None:
        if self._task and not self._task.done():
            self._task.cancel()
            try:
                await self._task
            except (asyncio.CancelledError, Exception):
                pass

    async def check(self) -> None:
        if self._task is None or not self._task.done():
            raise RuntimeError("starting")
        exc = self._task.exception()
        if exc is not None:
            raise RuntimeError(f"startup failed: {exc!r}")

    def as_check(self) -> ReadinessCheck:
        return ReadinessCheck(self.name, self.check)


async def run_checks(checks: list[ReadinessCheck]) -> tuple[bool, dict[str, str]]:
    async def one(c: ReadinessCheck) -> str:
        try:
            result = await asyncio.wait_for(c.check(), c.timeout)
        except Exception as exc:  # a failing check is the answer, not an error of /readyz
            return str(exc) or type(exc).__name__
        return "not ready" if result is False else "ok"

    results = await asyncio.gather(*(one(c) for c in checks))
    report = {c.name: r for c, r in zip(checks, results, strict=True)}
    return all(r == "ok" for r in results), report
