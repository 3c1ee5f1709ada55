"""The kit's app factory: envelope, request ids, health, metrics, body limit."""

from __future__ import annotations

import asyncio

import pytest
from fastapi import APIRouter
from fastapi.testclient import TestClient

from robogpt_shared.contracts.base import Contract
from robogpt_shared.kit.app import create_service_app
from robogpt_shared.kit.errors import Conflict, InvalidInput, NotFound, ServiceError
from robogpt_shared.kit.health import ReadinessCheck
from robogpt_shared.kit.settings import ServiceSettings


class EchoRequest(Contract):
    text: str
    times: int = 1


class EchoResponse(Contract):
    text: str


class Teapot(InvalidInput):
    code = "test_teapot"


def make_app(*, ready: bool = True, startup=None, limit: int = 1024):
    router = APIRouter()
    state = {"writes": 0}

    @router.post("/echo", response_model=EchoResponse)
    async def echo(req: EchoRequest) -> EchoResponse:
        if req.text == "teapot":
            raise Teapot("no tea", detail={"why": "test"})
        if req.text == "boom":
            raise RuntimeError("unexpected")
        state["writes"] += 1
        return EchoResponse(text=req.text * req.times)

    async def check() -> None:
        if not ready:
            raise RuntimeError("dependency down")

    settings = ServiceSettings(max_body_bytes=limit)
    app = create_service_app(
        name="test", version="0", settings=settings, routers=[router],
        readiness=[ReadinessCheck("dep", check)], startup=startup,
    )
    return app, state


def test_echo_and_request_id_roundtrip():
    app, _ = make_app()
    with TestClient(app) as c:
        r = c.post("/echo", json={"text": "ab", "times": 2}, headers={"X-Request-ID": "abc-123"})
        assert r.status_code == 200 and r.json() == {"text": "abab"}
        assert r.headers["X-Request-ID"] == "abc-123"
        minted = c.post("/echo", json={"text": "a"}).headers["X-Request-ID"]
        assert len(minted) == 32


@pytest.mark.parametrize(
    ("body", "status", "code"),
    [
        ({"text": "a", "extra": 1}, 422, "invalid_input"),
        ({"text": 5}, 422, "invalid_input"),
        ({}, 422, "invalid_input"),
        ({"text": "teapot"}, 422, "test_teapot"),
        ({"text": "boom"}, 500, "internal_error"),
    ],
)
def test_errors_use_the_envelope(body, status, code):
    app, state = make_app()
    with TestClient(app, raise_server_exceptions=False) as c:
        r = c.post("/echo", json=body, headers={"X-Request-ID": "rid1"})
    assert r.status_code == status
    err = r.json()["error"]
    assert err["code"] == code and err["request_id"] == "rid1" and err["message"]
    assert state["writes"] == 0


def test_malformed_json_unknown_route_method_and_size_limit():
    app, state = make_app(limit=64)
    with TestClient(app) as c:
        r = c.post("/echo", content=b"{not json", headers={"content-type": "application/json"})
        assert (r.status_code, r.json()["error"]["code"]) == (400, "malformed_json")
        r = c.get("/nope")
        assert (r.status_code, r.json()["error"]["code"]) == (404, "not_found")
        r = c.get("/echo")
        assert (r.status_code, r.json()["error"]["code"]) == (405, "method_not_allowed")
        r = c.post("/echo", json={"text": "x" * 200})
        assert (r.status_code, r.json()["error"]["code"]) == (413, "payload_too_large")
    assert state["writes"] == 0


def test_body_limit_without_content_length():
    app, state = make_app(limit=64)

    def chunks():
        yield b'{"text": "'
        yield b"x" * 200
        yield b'"}'

    with TestClient(app) as c:
        r = c.post("/echo", content=chunks(), headers={"content-type": "application/json"})
    assert (r.status_code, r.json()["error"]["code"]) == (413, "payload_too_large")
    assert state["writes"] == 0


def test_readiness_reflects_checks_and_startup():
    gate = asyncio.Event()

    async def startup():
        await gate.wait()

    app, _ = make_app(startup=startup)
    with TestClient(app) as c:
        assert c.get("/livez").status_code == 200
        r = c.get("/readyz")
        assert r.status_code == 503 and r.json()["checks"]["test-startup"] == "starting"
        c.portal.call(gate.set)
        for _ in range(50):
            if c.get("/readyz").status_code == 200:
                break
        assert c.get("/readyz").json()["status"] == "ready"

    app, _ = make_app(ready=False)
    with TestClient(app) as c:
        r = c.get("/readyz")
        assert r.status_code == 503 and r.json()["checks"]["dep"] == "dependency down"


def test_metrics_count_requests_by_route():
    app, _ = make_app()
    with TestClient(app) as c:
        c.post("/echo", json={"text": "a"})
        text = c.get("/metrics").text
    assert 'http_requests_total{method="POST",route="/echo",status="200"} 1.0' in text
    assert "http_request_duration_seconds_bucket" in text


def test_service_error_registry_maps_codes():
    from robogpt_shared.kit.errors import error_class_for

    assert error_class_for("test_teapot", 422) is Teapot
    assert error_class_for("conflict", 409) is Conflict
    assert error_class_for("never_heard_of", 404) is NotFound
    assert error_class_for("never_heard_of", 418) is ServiceError


def test_oversized_body_answer_carries_the_request_id():
    app, _ = make_app(limit=64)
    with TestClient(app) as c:
        r = c.post("/echo", json={"text": "x" * 200}, headers={"X-Request-ID": "big-1"})
    assert r.status_code == 413 and r.headers["X-Request-ID"] == "big-1"
    assert r.json()["error"]["request_id"] == "big-1"


def test_an_error_code_belongs_to_one_class():
    with pytest.raises(TypeError, match="taken by"):
        class AnotherTeapot(InvalidInput):
            code = "test_teapot"


def test_redis_unreachable_is_a_503_with_retry_after_not_a_500():
    import redis.asyncio as aioredis
    from redis.exceptions import TimeoutError as RedisTimeout

    from robogpt_shared.redis_server import free_port

    router = APIRouter()
    dead = aioredis.Redis.from_url(f"redis://127.0.0.1:{free_port()}/0", socket_connect_timeout=0.2)

    @router.get("/thing")
    async def thing() -> dict:
        return {"n": await dead.get("k")}

    @router.get("/slow")
    async def slow() -> dict:
        raise RedisTimeout("Timeout reading from socket")

    app = create_service_app(name="test", version="0", settings=ServiceSettings(), routers=[router])
    with TestClient(app, raise_server_exceptions=False) as c:
        for url in ("/thing", "/slow"):
            r = c.get(url)
            assert r.status_code == 503 and r.json()["error"]["code"] == "unavailable", r.text
            assert r.headers["Retry-After"] == "1"


def test_an_error_can_say_when_to_retry():
    from robogpt_shared.kit.errors import Unavailable

    router = APIRouter()

    @router.get("/full")
    async def full() -> dict:
        raise Unavailable("full", retry_after=42.2)

    app = create_service_app(name="test", version="0", settings=ServiceSettings(), routers=[router])
    with TestClient(app) as c:
        r = c.get("/full")
        assert (r.status_code, r.headers["Retry-After"]) == (503, "42")
        assert c.get("/livez").headers.get("Retry-After") is None


def test_an_internal_service_with_a_token_answers_only_those_who_carry_it(monkeypatch):
    from robogpt_shared.clients.planner import PlannerClient
    from robogpt_shared.kit.settings import INTERNAL_TOKEN_ENV, INTERNAL_TOKEN_HEADER

    monkeypatch.setenv(INTERNAL_TOKEN_ENV, "s" * 24)
    settings = ServiceSettings()
    assert settings.internal_token == "s" * 24
    router = APIRouter()

    @router.get("/secret")
    async def secret() -> dict:
        return {"ok": True}

    inside = create_service_app(name="test", version="0", settings=settings, routers=[router])
    public = create_service_app(name="pub", version="0", settings=settings, routers=[router], internal=False)
    with TestClient(inside) as c:
        r = c.get("/secret")
        assert (r.status_code, r.json()["error"]["code"]) == (401, "unauthorized")
        assert c.get("/secret", headers={INTERNAL_TOKEN_HEADER: "wrong"}).status_code == 401
        assert c.get("/secret", headers={INTERNAL_TOKEN_HEADER: "s" * 24}).json() == {"ok": True}
        for open_path in ("/livez", "/readyz", "/metrics", "/openapi.json"):
            assert c.get(open_path).status_code == 200, open_path
    with TestClient(public) as c:
        assert c.get("/secret").json() == {"ok": True}
    # the typed clients send the stack's token by themselves
    client = PlannerClient("http://x")
    assert client._http.headers[INTERNAL_TOKEN_HEADER] == "s" * 24
    monkeypatch.setenv(INTERNAL_TOKEN_ENV, "")
    assert ServiceSettings().internal_token is None
