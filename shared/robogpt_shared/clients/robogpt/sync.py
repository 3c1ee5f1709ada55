"""`RoboGPT`: the synchronous client, an `AsyncRoboGPT` on its own loop in a thread."""

from __future__ import annotations

import asyncio
import os
import threading
import weakref
from collections.abc import Coroutine, Iterator
from concurrent.futures import Future
from datetime import datetime
from typing import Any

import httpx

from robogpt_shared.clients.robogpt.aio import AsyncEpisodes, AsyncRoboGPT
from robogpt_shared.clients.robogpt.stream import (
    DEFAULT_URL,
    FOLLOW_RECONNECTS,
    EpisodeEvent,
    T,
    _from_stack,
)
from robogpt_shared.contracts.orchestrator import (
    CreateEpisodeResponse,
    EpisodeListResponse,
    EpisodeOptions,
    EpisodeResponse,
    ProceduralTask,
)
from robogpt_shared.contracts.planner import PlanOptions, PlanResponse


class _LoopThread:
    """An event loop running in a daemon thread; `run()` blocks on a coroutine there."""

    def __init__(self) -> None:
        self.loop = asyncio.new_event_loop()
        self.thread = threading.Thread(target=self.loop.run_forever, name="robogpt-client", daemon=True)
        self.thread.start()

    def run(self, coro: Coroutine[Any, Any, T]) -> T:
        if self.loop.is_closed():
            coro.close()
            raise RuntimeError("this RoboGPT client is closed")
        if threading.current_thread() is self.thread:
            coro.close()
            raise RuntimeError("a RoboGPT (sync) call from its own loop: use AsyncRoboGPT there")
        future: Future[T] = asyncio.run_coroutine_threadsafe(coro, self.loop)
        try:
            return future.result()
        except BaseException:  # KeyboardInterrupt in a notebook: stop the call on the loop too
            future.cancel()
            raise

    @staticmethod
    def shutdown(loop: asyncio.AbstractEventLoop, thread: threading.Thread, client: AsyncRoboGPT) -> None:
        if loop.is_closed():
            return
        if thread.is_alive():
            try:
                asyncio.run_coroutine_threadsafe(client.aclose(), loop).result(timeout=5)
            except Exception:  # noqa: BLE001 - closing: nothing more to do with it
                pass
            loop.call_soon_threadsafe(loop.stop)
            thread.join(timeout=5)
        if not thread.is_alive():
            loop.close()


class Episodes:
    """`client.episodes` of the synchronous client: as AsyncEpisodes, blocking."""

    def __init__(self, runner: _LoopThread, episodes: AsyncEpisodes) -> None:
        self._run = runner.run
        self._episodes = episodes

    def create(
        self,
        instruction: str,
        *,
        trajectory: str | None = None,
        file: str | os.PathLike[str] | None = None,
        procedural: dict[str, Any] | ProceduralTask | None = None,
        annotation: int = 0,
        step_instructions: list[str] | None = None,
        options: EpisodeOptions | dict[str, Any] | None = None,
        idempotency_key: str | None = None,
    ) -> CreateEpisodeResponse:
        return self._run(self._episodes.create(
            instruction, trajectory=trajectory, file=file, procedural=procedural, annotation=annotation,
            step_instructions=step_instructions, options=options, idempotency_key=idempotency_key))

    create.__doc__ = AsyncEpisodes.create.__doc__

    def get(self, episode_id: str) -> EpisodeResponse:
        return self._run(self._episodes.get(episode_id))

    def list(self, limit: int = 50, before: datetime | None = None) -> EpisodeListResponse:
        return self._run(self._episodes.list(limit, before))

    list.__doc__ = AsyncEpisodes.list.__doc__

    def cancel(self, episode_id: str) -> EpisodeResponse:
        return self._run(self._episodes.cancel(episode_id))

    cancel.__doc__ = AsyncEpisodes.cancel.__doc__

    def follow(self, episode_id: str, after: str | None = None, *,
               reconnects: int = FOLLOW_RECONNECTS) -> Iterator[EpisodeEvent]:
        stream = self._episodes.follow(episode_id, after, reconnects=reconnects)

        async def step() -> EpisodeEvent | None:
            try:
                return await anext(stream)
            except StopAsyncIteration:
                return None

        try:
            while (event := self._run(step())) is not None:
                yield event
        finally:
            try:
                self._run(stream.aclose())
            except RuntimeError:
                pass  # the client was closed first

    follow.__doc__ = AsyncEpisodes.follow.__doc__

    def wait(self, episode_id: str, timeout: float | None = 600.0, poll: float = 1.0) -> EpisodeResponse:
        return self._run(self._episodes.wait(episode_id, timeout, poll))

    wait.__doc__ = AsyncEpisodes.wait.__doc__


class RoboGPT:
    """The synchronous client, the same API as AsyncRoboGPT (which it runs on a loop of its own in a
    background thread: safe inside a running event loop, e.g. a Jupyter notebook)."""

    def __init__(
        self,
        base_url: str = DEFAULT_URL,
        *,
        api_token: str | None = None,
        planner_url: str | None = None,
        internal_token: str | None = None,
        timeout: float = 30.0,
        retries: int = 2,
        transport: httpx.AsyncBaseTransport | None = None,
    ) -> None:
        self._async = AsyncRoboGPT(base_url, api_token=api_token, planner_url=planner_url,
                                   internal_token=internal_token, timeout=timeout, retries=retries,
                                   transport=transport)
        self._runner = _LoopThread()
        self._closer = weakref.finalize(self, _LoopThread.shutdown, self._runner.loop,
                                        self._runner.thread, self._async)
        self.base_url = self._async.base_url
        self.planner_url = self._async.planner_url
        self.episodes = Episodes(self._runner, self._async.episodes)

    @classmethod
    def from_stack(cls, home: str | os.PathLike[str] | None = None, **kwargs: Any) -> RoboGPT:
        """A client of the stack `robogpt up` runs from `home` (default `ROBOGPT_HOME`, else
        `./.robogpt`): its orchestrator and planner URLs, its internal token (and the orchestrator's
        API token when the stack gave it one); `kwargs` override."""
        return cls(**(_from_stack(home) | kwargs))

    def plan(
        self,
        instruction: str,
        *,
        steps: list[str] | None = None,
        backend: str | None = None,
        prefix: str | None = None,
        options: PlanOptions | dict[str, Any] | None = None,
    ) -> PlanResponse:
        return self._runner.run(self._async.plan(instruction, steps=steps, backend=backend, prefix=prefix,
                                                 options=options))

    plan.__doc__ = AsyncRoboGPT.plan.__doc__

    def close(self) -> None:
        self._closer()

    def __enter__(self) -> RoboGPT:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
