"""`openai`: any OpenAI-compatible chat server (vLLM, llama.cpp server, ...).

POST `{base_url}/chat/completions` with the chat prompt (`prompt.py`), temperature and token limit
from the request's options, and — where `PLANNER_OPENAI_JSON_SCHEMA` is on — a `response_format` of
type `json_schema` so the server constrains the answer to `{"subgoals": [...]}`. A server that
rejects `response_format` (HTTP 400/422 naming it) is asked again without it and remembered.
Server down or timing out → 503 `backend_unavailable`; an answer that is not a chat completion or
holds no subgoals → 502 `invalid_model_output`.
"""

from __future__ import annotations

import asyncio
from collections.abc import Sequence
from typing import Any

import httpx
from robogpt_shared.contracts.planner import BackendUnavailable, InvalidModelOutput, PlanRequest
from robogpt_shared.kit.errors import ServiceError

from robogpt_planner.backends.base import BackendPlan, plan_each
from robogpt_planner.backends.from_subgoals import matcher, plan_from_answer
from robogpt_planner.match import Matcher
from robogpt_planner.prompt import SUBGOALS_SCHEMA, chat_messages
from robogpt_planner.settings import PlannerSettings

CONCURRENCY = 8


class OpenAIBackend:
    name = "openai"

    def __init__(self, settings: PlannerSettings, matcher: Matcher, warm_matcher=None) -> None:
        self.base_url = (settings.openai_base_url or "").rstrip("/")
        self.model = settings.openai_model
        self._key = settings.openai_api_key
        self._schema = settings.openai_json_schema
        self._timeout = settings.openai_timeout_s
        self._matcher = matcher
        self._warm_matcher = warm_matcher
        self._client: httpx.AsyncClient | None = None
        self._error: str | None = None

    async def warmup(self) -> None:
        if not self.base_url:
            self._error = "PLANNER_OPENAI_BASE_URL is not set"
            raise BackendUnavailable(self._error)
        if self._warm_matcher:
            await asyncio.to_thread(self._warm_matcher)
        headers = {"Authorization": f"Bearer {self._key}"} if self._key else {}
        self._client = httpx.AsyncClient(base_url=self.base_url, headers=headers, timeout=self._timeout)

    def is_ready(self) -> bool:
        return self._client is not None

    def not_ready_reason(self) -> str | None:
        return None if self._client else (self._error or "starting")

    async def aclose(self) -> None:
        if self._client:
            await self._client.aclose()

    def _body(self, request: PlanRequest, schema: bool) -> dict[str, Any]:
        options = request.options
        body: dict[str, Any] = {
            "model": self.model,
            "messages": chat_messages(request),
            "temperature": options.temperature if options else 0.0,
            "max_tokens": options.max_new_tokens if options else 256,
        }
        if schema:
            body["response_format"] = {
                "type": "json_schema",
                "json_schema": {"name": "roboplanner_subgoals", "schema": SUBGOALS_SCHEMA, "strict": True},
            }
        return body

    async def _complete(self, request: PlanRequest) -> str:
        assert self._client is not None
        timeout = request.options.timeout_s if request.options and request.options.timeout_s else self._timeout
        try:
            response = await self._client.post("/chat/completions", json=self._body(request, self._schema),
                                               timeout=timeout)
            if self._schema and response.status_code in (400, 422) and "response_format" in response.text:
                self._schema = False  # this server cannot constrain output: ask plainly from now on
                response = await self._client.post("/chat/completions", json=self._body(request, False),
                                                   timeout=timeout)
        except (httpx.ConnectError, httpx.ConnectTimeout, httpx.ReadTimeout, httpx.WriteTimeout,
                httpx.PoolTimeout, httpx.RemoteProtocolError) as exc:
            raise BackendUnavailable(f"OpenAI-compatible server at {self.base_url} is unreachable: "
                                     f"{type(exc).__name__}", detail={"base_url": self.base_url}) from exc
        if response.status_code >= 500:
            raise BackendUnavailable(f"OpenAI-compatible server answered HTTP {response.status_code}",
                                     detail={"base_url": self.base_url, "body": response.text[:300]})
        if response.status_code != 200:
            raise InvalidModelOutput(f"OpenAI-compatible server refused the request: HTTP {response.status_code}",
                                     detail={"body": response.text[:300]})
        try:
            content = response.json()["choices"][0]["message"]["content"]
        except (ValueError, KeyError, IndexError, TypeError) as exc:
            raise InvalidModelOutput("the server's answer is not a chat completion",
                                     detail={"body": response.text[:300]}) from exc
        if not isinstance(content, str):
            raise InvalidModelOutput("the chat completion has no text content")
        return content

    async def plan(self, request: PlanRequest) -> BackendPlan:
        if self._client is None:
            raise BackendUnavailable(self.not_ready_reason() or "not ready")
        answer = await self._complete(request)
        return plan_from_answer(answer, self._matcher)

    async def plan_batch(self, requests: Sequence[PlanRequest]) -> list[BackendPlan | ServiceError]:
        """Up to `CONCURRENCY` requests in flight: servers like vLLM batch concurrent requests."""
        gate = asyncio.Semaphore(CONCURRENCY)

        async def one(chunk: PlanRequest) -> BackendPlan | ServiceError:
            async with gate:
                return (await plan_each(self, [chunk]))[0]

        return list(await asyncio.gather(*(one(r) for r in requests)))


def create(settings: PlannerSettings) -> OpenAIBackend:
    """The registry's factory (robogpt_planner.registry)."""
    return OpenAIBackend(settings, *matcher(settings))
