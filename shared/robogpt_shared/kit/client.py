"""The typed async HTTP client every service client derives from.

It maps the error envelope back to the registered `ServiceError` class, retries with exponential
backoff only for idempotent calls (connection errors, 502/503/504), and forwards the request id of
the request being served so one id follows a call through every service.
"""

from __future__ import annotations

import asyncio
import logging
import os
from typing import Any, TypeVar

import httpx
from pydantic import BaseModel, ValidationError

from robogpt_shared.kit.errors import ServiceError, Timeout, Unavailable, UpstreamError, error_class_for
from robogpt_shared.kit.logging import request_id_var
from robogpt_shared.kit.settings import INTERNAL_TOKEN_ENV, INTERNAL_TOKEN_HEADER

T = TypeVar("T", bound=BaseModel)
RETRY_STATUSES = frozenset({502, 503, 504})
log = logging.getLogger("robogpt.client")


class ServiceClient:
    service = "service"

    def __init__(
        self,
        base_url: str,
        *,
        timeout: float = 10.0,
        retries: int = 2,
        backoff: float = 0.1,
        transport: httpx.AsyncBaseTransport | None = None,
        headers: dict[str, str] | None = None,
    ) -> None:
        self.base_url = base_url.rstrip("/")
        self.retries = retries
        self.backoff = backoff
        headers = dict(headers or {})
        token = os.environ.get(INTERNAL_TOKEN_ENV)
        if token:  # the stack's shared secret: internal services ask for it (the orchestrator ignores it)
            headers.setdefault(INTERNAL_TOKEN_HEADER, token)
        self._http = httpx.AsyncClient(base_url=self.base_url, timeout=timeout, transport=transport, headers=headers)

    async def __aenter__(self) -> ServiceClient:
        return self

    async def __aexit__(self, *exc: object) -> None:
        await self.aclose()

    async def warmup(self) -> None:
        """Nothing to load on this side: the service warms itself up (kit.lifecycle.Lifecycle)."""

    async def ready(self) -> bool:
        """Whether the service's `/readyz` answers ok now."""
        try:
            response = await self._http.get("/readyz")
        except httpx.HTTPError:
            return False
        return response.status_code == 200

    async def aclose(self) -> None:
        await self._http.aclose()

    async def request(
        self,
        method: str,
        path: str,
        *,
        json: Any = None,
        response_model: type[T] | None = None,
        idempotent: bool = False,
        headers: dict[str, str] | None = None,
        params: dict[str, Any] | None = None,
    ) -> Any:
        send_headers = dict(headers or {})
        rid = request_id_var.get()
        if rid:
            send_headers.setdefault("X-Request-ID", rid)
        if isinstance(json, BaseModel):
            json = json.model_dump(mode="json", exclude_none=True)
        attempts = 1 + (self.retries if idempotent else 0)
        for attempt in range(attempts):
            last = attempt == attempts - 1
            try:
                response = await self._http.request(method, path, json=json, headers=send_headers, params=params)
            except httpx.TimeoutException as exc:
                if last:
                    raise Timeout(f"{self.service} timed out on {method} {path}", detail=str(exc)) from exc
            except httpx.TransportError as exc:
                if last:
                    raise Unavailable(f"{self.service} unreachable at {self.base_url}", detail=str(exc)) from exc
            else:
                if response.status_code in RETRY_STATUSES and not last:
                    pass  # retry below
                else:
                    return self._decode(response, response_model)
            await asyncio.sleep(self.backoff * (2**attempt))
        raise AssertionError("unreachable")

    def _decode(self, response: httpx.Response, response_model: type[T] | None) -> Any:
        if response.is_success:
            if response_model is None:
                return response.json() if response.content else None
            try:
                return response_model.model_validate_json(response.content)
            except ValidationError as exc:
                raise UpstreamError(
                    f"{self.service} answered outside its contract", detail=exc.errors(include_url=False)
                ) from exc
        raise self._error(response)

    def _error(self, response: httpx.Response) -> ServiceError:
        try:
            err = response.json()["error"]
            code, message = str(err["code"]), str(err["message"])
            detail = err.get("detail")
        except (ValueError, KeyError, TypeError):
            return UpstreamError(
                f"{self.service} answered {response.status_code} without an error envelope",
                detail=response.text[:500],
            )
        from robogpt_shared.contracts import load_all  # noqa: PLC0415 - contracts import the kit

        load_all()
        cls = error_class_for(code, response.status_code)
        exc = cls(message, detail=detail)
        if exc.code != code:
            exc.code = code  # keep the wire code even when only the generic class is known here
        return exc
