"""`AsyncRoboGPT`: the asyncio client (see robogpt_shared.clients.robogpt)."""

from __future__ import annotations

import asyncio
import os
import uuid
from collections.abc import AsyncIterator
from contextlib import aclosing
from datetime import datetime
from typing import Any

import httpx

from robogpt_shared.clients.planner import PlannerClient
from robogpt_shared.clients.robogpt.stream import (
    API_TOKEN_ENV,
    DEFAULT_PLANNER_URL,
    DEFAULT_URL,
    FOLLOW_RECONNECTS,
    RECONNECT_CAP_S,
    WAIT_RECONNECTS,
    EpisodeEvent,
    EpisodeWaitTimeout,
    _from_stack,
    _Orchestrator,
    _path_id,
    _validated,
    log,
)
from robogpt_shared.contracts.orchestrator import (
    CreateEpisodeRequest,
    CreateEpisodeResponse,
    EpisodeListResponse,
    EpisodeOptions,
    EpisodeResponse,
    ProceduralTask,
)
from robogpt_shared.contracts.planner import PlanOptions, PlanRequest, PlanResponse
from robogpt_shared.kit.errors import (
    Timeout,
    Unavailable,
    UpstreamError,
)
from robogpt_shared.kit.settings import INTERNAL_TOKEN_ENV, INTERNAL_TOKEN_HEADER


class AsyncEpisodes:
    """`client.episodes`: create, get, list, cancel, follow and wait for episodes."""

    def __init__(self, orchestrator: _Orchestrator) -> None:
        self._orchestrator = orchestrator

    async def create(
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
        """Queue an episode: an ALFRED task by `trajectory` id (`valid_seen/<task_folder>/<trial>`)
        or by `file` (a traj_data.json in the orchestrator's data folders), or a `procedural` spec;
        exactly one. Retried under one Idempotency-Key (`idempotency_key`, else a new one)."""
        given = {"trajectory": trajectory, "file": file, "procedural": procedural}
        chosen = [name for name, value in given.items() if value is not None]
        if len(chosen) != 1:
            raise ValueError("give exactly one of trajectory, file, procedural "
                             f"(got {', '.join(chosen) or 'none'})")
        task: dict[str, Any] | ProceduralTask
        if procedural is not None:
            task = (procedural if isinstance(procedural, ProceduralTask)
                    else {"kind": "procedural", "spec": procedural})
        else:
            task = {"kind": "alfred", "annotation": annotation,
                    **({"trajectory": trajectory} if trajectory is not None else {}),
                    **({"file": os.fspath(file)} if file is not None else {})}
        body: dict[str, Any] = {"instruction": instruction, "task": task}
        if step_instructions is not None:
            body["step_instructions"] = list(step_instructions)
        if options is not None:
            body["options"] = options
        request = _validated(CreateEpisodeRequest, body, "episode request")
        key = idempotency_key or uuid.uuid4().hex  # one per call: its retries never make two episodes
        return await self._orchestrator.create_episode(request, idempotency_key=key)

    async def get(self, episode_id: str) -> EpisodeResponse:
        return await self._orchestrator.get_episode(_path_id(episode_id))

    async def list(self, limit: int = 50, before: datetime | None = None) -> EpisodeListResponse:
        """Newest first; pass the answer's `next_before` as `before` for the page after."""
        return await self._orchestrator.list_episodes(before=before, limit=limit)

    async def cancel(self, episode_id: str) -> EpisodeResponse:
        """Cancel it (the worker stops at its next write); `EpisodeFinished` if it already ended."""
        return await self._orchestrator.cancel_episode(_path_id(episode_id))

    async def follow(self, episode_id: str, after: str | None = None, *,
                     reconnects: int = FOLLOW_RECONNECTS) -> AsyncIterator[EpisodeEvent]:
        """The episode's events as they happen (from its first, or after the event id `after`),
        ending after the event that ends the episode. A dropped stream (connection lost, 502/503/504,
        the server's `unavailable` event) is resumed with Last-Event-ID, so no event is missed or
        repeated; after `reconnects` connections in a row that bring nothing, the last error is raised."""
        last_id, failures, retry_ms = after, 0, None
        while True:
            got_event, error = False, None
            try:
                async with aclosing(self._orchestrator.event_stream(episode_id, last_id)) as stream:
                    async for kind, item in stream:
                        if kind == "retry":
                            retry_ms = item
                            continue
                        if item.type == "unavailable":  # the server lost Redis: reconnect after `retry`
                            error = Unavailable("the orchestrator's event stream is unavailable",
                                                detail=item.data)
                            break
                        got_event, failures, retry_ms = True, 0, None
                        last_id = item.id or last_id
                        yield item
                        if item.finished:
                            return
            except (Unavailable, Timeout, UpstreamError) as exc:
                if isinstance(exc, UpstreamError) and type(exc) is not UpstreamError:
                    raise  # a bad event, or a 502 of its own meaning: not a flaky hop
                error = exc
            except httpx.TimeoutException as exc:
                error = Timeout("orchestrator's event stream timed out", detail=str(exc))
            except httpx.TransportError as exc:
                error = Unavailable("orchestrator's event stream dropped", detail=str(exc))
            if error is None:  # the server ended the stream: it does when the episode has ended
                try:
                    if (await self.get(episode_id)).status.finished:
                        return
                except (Unavailable, Timeout) as exc:
                    error = exc
            if not got_event:
                failures += 1
                if failures > reconnects:
                    raise error or Unavailable(f"the event stream of episode {episode_id} "
                                               "ends without events")
            delay = (retry_ms / 1000 if retry_ms is not None
                     else min(0.25 * 2 ** max(failures - 1, 0), RECONNECT_CAP_S))
            log.info("event stream of %s ended (%s); resuming after %s in %.2f s", episode_id,
                     error or "closed", last_id or "the start", delay)
            await asyncio.sleep(delay)

    async def wait(self, episode_id: str, timeout: float | None = 600.0,
                   poll: float = 1.0) -> EpisodeResponse:
        """The episode once it has ended (succeeded, failed or cancelled). Follows its events, and
        polls every `poll` s when the stream cannot be had; `EpisodeWaitTimeout` after `timeout` s."""
        last: EpisodeResponse | None = None
        try:
            async with asyncio.timeout(timeout) as scope:
                last = await self.get(episode_id)
                if last.status.finished:
                    return last
                try:  # a stream that cannot be had twice in a row: polling does as well
                    async for _ in self.follow(episode_id, reconnects=WAIT_RECONNECTS):
                        pass
                except (Unavailable, Timeout, UpstreamError) as exc:
                    log.info("cannot follow episode %s (%s); polling every %g s", episode_id, exc, poll)
                while True:
                    try:
                        last = await self.get(episode_id)
                        if last.status.finished:
                            return last
                    except (Unavailable, Timeout):
                        pass  # keep polling until the deadline
                    await asyncio.sleep(poll)
        except TimeoutError:
            if not scope.expired():
                raise
            raise EpisodeWaitTimeout(episode_id, timeout, last) from None


class AsyncRoboGPT:
    """The asyncio client: `episodes` (the orchestrator) and `plan()` (the planner).

    `api_token`: the orchestrator's API token (default: `ORCHESTRATOR_API_TOKEN`); `internal_token`:
    the stack's token for the planner (default: `ROBOGPT_INTERNAL_TOKEN`); `timeout`: seconds per
    request; `retries`: extra tries of an idempotent call (reads, plans, creates). `transport` is
    for tests (an httpx transport both connections use)."""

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
        api_token = api_token if api_token is not None else os.environ.get(API_TOKEN_ENV) or None
        if internal_token is None:
            internal_token = os.environ.get(INTERNAL_TOKEN_ENV) or None
        self.base_url = base_url.rstrip("/")
        self.planner_url = (planner_url or DEFAULT_PLANNER_URL).rstrip("/")
        self._orchestrator = _Orchestrator(
            self.base_url, timeout=timeout, retries=retries, transport=transport,
            headers={"Authorization": f"Bearer {api_token}"} if api_token else None)
        # the stack's secret goes to the internal services only, never to the public API
        self._orchestrator._http.headers.pop(INTERNAL_TOKEN_HEADER, None)
        self._planner = PlannerClient(
            self.planner_url, timeout=timeout, retries=retries, transport=transport,
            headers={INTERNAL_TOKEN_HEADER: internal_token} if internal_token else None)
        self.episodes = AsyncEpisodes(self._orchestrator)

    @classmethod
    def from_stack(cls, home: str | os.PathLike[str] | None = None, **kwargs: Any) -> AsyncRoboGPT:
        """A client of the stack `robogpt up` runs from `home` (default `ROBOGPT_HOME`, else
        `./.robogpt`): its orchestrator and planner URLs, its internal token (and the orchestrator's
        API token when the stack gave it one); `kwargs` override."""
        return cls(**(_from_stack(home) | kwargs))

    async def plan(
        self,
        instruction: str,
        *,
        steps: list[str] | None = None,
        backend: str | None = None,
        prefix: str | None = None,
        options: PlanOptions | dict[str, Any] | None = None,
    ) -> PlanResponse:
        """The planner's plan for `instruction` (`steps`: step-by-step instructions; `backend`:
        `robo`, `template`, ... — default the planner's own; `prefix`: what the room holds)."""
        body = {"instruction": instruction, "steps": steps, "backend": backend, "prefix": prefix,
                "options": options}
        request = _validated(PlanRequest, {k: v for k, v in body.items() if v is not None}, "plan request")
        return await self._planner.plan(request)

    async def aclose(self) -> None:
        await self._orchestrator.aclose()
        await self._planner.aclose()

    async def __aenter__(self) -> AsyncRoboGPT:
        return self

    async def __aexit__(self, *exc: object) -> None:
        await self.aclose()
