"""The typed client: envelope back to exceptions, retries only when idempotent, request-id forwarding."""

from __future__ import annotations

import httpx
import pytest

from robogpt_shared.contracts.base import Contract
from robogpt_shared.kit.client import ServiceClient
from robogpt_shared.kit.errors import InvalidInput, Timeout, Unavailable, UpstreamError
from robogpt_shared.kit.logging import request_id_var


class Pong(Contract):
    n: int


class Flaky:
    def __init__(self, failures: int, status: int = 503):
        self.failures, self.status, self.calls, self.seen_ids = failures, status, 0, []

    def __call__(self, request: httpx.Request) -> httpx.Response:
        self.calls += 1
        self.seen_ids.append(request.headers.get("X-Request-ID"))
        if self.calls <= self.failures:
            return httpx.Response(self.status, json={"error": {"code": "unavailable", "message": "busy",
                                                               "detail": None, "request_id": None}})
        return httpx.Response(200, json={"n": self.calls})


async def test_idempotent_calls_retry_then_succeed():
    handler = Flaky(failures=2)
    client = ServiceClient("http://svc", transport=httpx.MockTransport(handler), retries=2, backoff=0)
    token = request_id_var.set("rid-7")
    try:
        pong = await client.request("GET", "/x", response_model=Pong, idempotent=True)
    finally:
        request_id_var.reset(token)
    assert pong.n == 3 and handler.calls == 3 and handler.seen_ids == ["rid-7"] * 3


async def test_non_idempotent_calls_do_not_retry():
    handler = Flaky(failures=1)
    client = ServiceClient("http://svc", transport=httpx.MockTransport(handler), retries=3, backoff=0)
    with pytest.raises(Unavailable):
        await client.request("POST", "/x", json={}, response_model=Pong)
    assert handler.calls == 1


async def test_envelope_maps_back_to_registered_class():
    def handler(_: httpx.Request) -> httpx.Response:
        return httpx.Response(422, json={"error": {"code": "invalid_input", "message": "bad",
                                                   "detail": {"f": 1}, "request_id": "r"}})

    client = ServiceClient("http://svc", transport=httpx.MockTransport(handler))
    with pytest.raises(InvalidInput) as info:
        await client.request("POST", "/x", json={})
    assert info.value.detail == {"f": 1} and info.value.message == "bad"


async def test_garbage_and_contract_violations_are_upstream_errors():
    responses = iter([httpx.Response(500, text="<html>oops"), httpx.Response(200, json={"n": "many"})])
    client = ServiceClient("http://svc", transport=httpx.MockTransport(lambda _: next(responses)))
    with pytest.raises(UpstreamError):
        await client.request("GET", "/x")
    with pytest.raises(UpstreamError):
        await client.request("GET", "/x", response_model=Pong)


async def test_transport_errors_become_unavailable_or_timeout():
    def refuse(request: httpx.Request) -> httpx.Response:
        raise httpx.ConnectError("refused", request=request)

    def slow(request: httpx.Request) -> httpx.Response:
        raise httpx.ReadTimeout("slow", request=request)

    with pytest.raises(Unavailable):
        await ServiceClient("http://svc", transport=httpx.MockTransport(refuse), backoff=0).request(
            "GET", "/x", idempotent=True)
    with pytest.raises(Timeout):
        await ServiceClient("http://svc", transport=httpx.MockTransport(slow), backoff=0).request("GET", "/x")
