"""The pieces both clients share: the event model, the orchestrator client with the event stream, and the SSE parser."""

from __future__ import annotations

import json
import logging
import os
from collections.abc import AsyncIterator
from pathlib import Path
from typing import Any, TypeVar
from urllib.parse import quote

from pydantic import BaseModel, ConfigDict, ValidationError

from robogpt_shared.clients.orchestrator import OrchestratorClient
from robogpt_shared.contracts.orchestrator import (
    EpisodeResponse,
    EpisodeStatus,
)
from robogpt_shared.kit.errors import (
    InvalidInput,
    UpstreamError,
)
from robogpt_shared.kit.logging import request_id_var
from robogpt_shared.stack_state import STATE_FILE, StackState, state_dir

DEFAULT_URL = "http://127.0.0.1:8000"
DEFAULT_PLANNER_URL = "http://127.0.0.1:8001"
API_TOKEN_ENV = "ORCHESTRATOR_API_TOKEN"
FOLLOW_RECONNECTS = 10  # connections in a row that bring no event before follow() gives up
WAIT_RECONNECTS = 2  # wait(): then it polls
RECONNECT_CAP_S = 5.0
log = logging.getLogger("robogpt.client")
T = TypeVar("T")
M = TypeVar("M", bound=BaseModel)


class EpisodeEvent(BaseModel):
    """One server-sent event of an episode: `type` is `status`, `plan`, `subgoal`, `step` or
    `replan`; `id` is its stream id (give it to `follow(after=...)` to resume after it)."""

    model_config = ConfigDict(frozen=True)

    id: str | None
    type: str
    data: dict[str, Any]

    @property
    def status(self) -> EpisodeStatus | None:
        """The episode's status, on a `status` event."""
        if self.type != "status":
            return None
        try:
            return EpisodeStatus(self.data.get("status"))
        except ValueError:
            return None

    @property
    def finished(self) -> bool:
        """Whether this event ends the episode (a `status` event with a final status)."""
        status = self.status
        return status is not None and status.finished


class EpisodeWaitTimeout(TimeoutError):
    """`wait()` ran out of time before the episode ended; `last` is the episode as last seen."""

    def __init__(self, episode_id: str, timeout: float, last: EpisodeResponse | None) -> None:
        status = last.status.value if last is not None else "unknown"
        super().__init__(f"episode {episode_id} still {status} after {timeout:g} s")
        self.episode_id = episode_id
        self.timeout = timeout
        self.last = last
        self.status = last.status if last is not None else None


def _validated(model: type[M], data: dict[str, Any], what: str) -> M:
    """The request model, or the InvalidInput the service would answer for it (nothing sent)."""
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        detail = exc.errors(include_url=False, include_context=False)
        raise InvalidInput(f"invalid {what}", detail=detail) from exc


def _path_id(episode_id: str) -> str:
    return quote(str(episode_id), safe="")


def _from_stack(home: str | os.PathLike[str] | None) -> dict[str, Any]:
    """The orchestrator's and the planner's URLs and the internal token of a stack `robogpt up` runs
    (robogpt_shared.stack_state, in `home`, else ROBOGPT_HOME's folder)."""
    folder = Path(home).resolve() if home is not None else state_dir()
    state = StackState.load(folder)
    if state is None:
        raise FileNotFoundError(f"no stack state at {folder / STATE_FILE}: start one with `robogpt up` "
                                "(or set ROBOGPT_HOME to its state folder)")
    urls = state.urls()
    if "orchestrator" not in urls:
        raise ValueError(f"{folder / STATE_FILE} names no orchestrator")
    found: dict[str, Any] = {"base_url": urls["orchestrator"], "planner_url": urls.get("planner"),
                             "internal_token": state.internal_token or None}
    orchestrator_env = next((p.env for p in state.processes if p.name == "orchestrator"), {})
    if orchestrator_env.get(API_TOKEN_ENV):  # given to the stack's orchestrator (else: the environment)
        found["api_token"] = orchestrator_env[API_TOKEN_ENV]
    return found


class _Orchestrator(OrchestratorClient):
    """The orchestrator's typed client, plus its event stream."""

    async def event_stream(self, episode_id: str,
                           last_event_id: str | None) -> AsyncIterator[tuple[str, Any]]:
        """("event", EpisodeEvent) per event and ("retry", ms) per `retry:` line, until the server
        ends the stream; an error answer raises its ServiceError."""
        headers = {"Accept": "text/event-stream", "Cache-Control": "no-cache"}
        if last_event_id:
            headers["Last-Event-ID"] = last_event_id
        rid = request_id_var.get()
        if rid:
            headers["X-Request-ID"] = rid
        parser = _SSEParser()
        path = f"/episodes/{_path_id(episode_id)}/events"
        async with self._http.stream("GET", path, headers=headers) as response:
            if not response.is_success:
                await response.aread()
                raise self._error(response)
            async for line in response.aiter_lines():
                item = parser.feed(line)
                if item is not None:
                    yield item


class _BadEvent(UpstreamError):
    """An event outside the stream's contract (its data not a JSON object): raised, never retried."""


class _SSEParser:
    """Server-sent events, line by line, as the HTML standard reads them (comments skipped, `data`
    lines joined, the last event id kept across events)."""

    def __init__(self) -> None:
        self.last_id: str | None = None
        self._event = ""
        self._data: list[str] = []

    def feed(self, line: str) -> tuple[str, Any] | None:
        if line == "":
            return self._dispatch()
        if line.startswith(":"):
            return None
        name, _, value = line.partition(":")
        value = value[1:] if value.startswith(" ") else value
        if name == "event":
            self._event = value
        elif name == "data":
            self._data.append(value)
        elif name == "id":
            if "\0" not in value:
                self.last_id = value or None
        elif name == "retry" and value.isdigit():
            return ("retry", int(value))
        return None

    def _dispatch(self) -> tuple[str, Any] | None:
        event, data = self._event or "message", self._data
        self._event, self._data = "", []
        if not data:
            return None
        text = "\n".join(data)
        try:
            payload = json.loads(text)
        except ValueError:
            payload = None
        if not isinstance(payload, dict):
            raise _BadEvent("orchestrator sent an event whose data is not a JSON object",
                            detail={"event": event, "data": text[:500]})
        return ("event", EpisodeEvent(id=self.last_id, type=event, data=payload))
