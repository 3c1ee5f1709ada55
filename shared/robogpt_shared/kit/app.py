"""The app factory every service uses: one error envelope, request ids, health, metrics, body limit.

Its OpenAPI document (robogpt_shared.kit.openapi) puts the envelope on every 4xx / 5xx response and
names each operation `<service>_<function>`; /metrics serves the process, platform and GC
collectors beside the HTTP metrics and the service's own.

A service's `create_app(settings)` builds its service object, its routers (`build_router(service)`)
and its readiness checks, then calls `create_service_app(...)`.
"""

from __future__ import annotations

import logging
import secrets
import time
import uuid
from collections.abc import Awaitable, Callable, Sequence
from contextlib import asynccontextmanager
from typing import Any

from fastapi import APIRouter, FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse, Response
from prometheus_client import (
    CONTENT_TYPE_LATEST,
    CollectorRegistry,
    Counter,
    GCCollector,
    Histogram,
    PlatformCollector,
    ProcessCollector,
    generate_latest,
)
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from redis.exceptions import ConnectionError as RedisConnectionError
from redis.exceptions import TimeoutError as RedisTimeoutError

from robogpt_shared.kit.errors import (
    BadRequest,
    MalformedJSON,
    MethodNotAllowed,
    NotFound,
    PayloadTooLarge,
    ServiceError,
    Unauthorized,
    Unavailable,
    UnsupportedMediaType,
)
from robogpt_shared.kit.health import ReadinessCheck, StartupTask, run_checks
from robogpt_shared.kit.logging import configure_logging, request_id_var
from robogpt_shared.kit.openapi import Readiness, document_errors, operation_ids
from robogpt_shared.kit.settings import INTERNAL_TOKEN_HEADER, ServiceSettings

REQUEST_ID_HEADER = "X-Request-ID"
HEALTH_PATHS = frozenset({"/livez", "/readyz", "/metrics"})
OPEN_PATHS = HEALTH_PATHS | {"/openapi.json", "/docs", "/redoc"}
PUBLIC_OPEN_PATHS = frozenset({"/livez", "/readyz"})  # with an API token, even docs and metrics need it
log = logging.getLogger("robogpt.kit")


def _error_response(exc: ServiceError, headers: dict[str, str] | None = None) -> JSONResponse:
    headers = dict(headers or {}) | ({"Retry-After": str(exc.retry_after)} if exc.retry_after else {})
    return JSONResponse(exc.envelope(request_id_var.get()), status_code=exc.status, headers=headers or None)


def _bearer(request: Request) -> str:
    auth = request.headers.get("authorization", "")
    return auth[7:] if auth.lower().startswith("bearer ") else request.headers.get("x-api-token", "")


def _guard(internal_token: str | None, api_token: str | None) -> Callable[[Request], Response | None]:
    """The one auth check: the stack's internal token (`X-Internal-Token`, health and docs open), or
    a public API token (`Authorization: Bearer` or `X-API-Token`; only /livez and /readyz open).
    Returns the 401 envelope for a request that lacks it, None for one that may pass."""
    internal = internal_token.encode() if internal_token else None
    public = api_token.encode() if api_token else None

    def refuse(request: Request) -> Response | None:
        path = request.url.path
        if internal is not None and path not in OPEN_PATHS and not secrets.compare_digest(
                request.headers.get(INTERNAL_TOKEN_HEADER, "").encode(), internal):
            return _error_response(Unauthorized(f"an internal service: send {INTERNAL_TOKEN_HEADER}"))
        if public is not None and path not in PUBLIC_OPEN_PATHS and not secrets.compare_digest(
                _bearer(request).encode(), public):
            return _error_response(Unauthorized("a valid API token is required"), {"WWW-Authenticate": "Bearer"})
        return None

    return refuse


def _known(exc: Exception) -> ServiceError | None:
    """An exception from outside our code that has a meaning for the caller: Redis unreachable is a
    503 that will pass, not a bug."""
    if isinstance(exc, RedisConnectionError | RedisTimeoutError):
        return Unavailable("redis is unreachable; retry shortly", detail={"type": type(exc).__name__})
    return None


class _BodyLimit:
    """413 for a body over `limit` bytes: by Content-Length up front, else while it streams in."""

    def __init__(self, app: ASGIApp, limit: int) -> None:
        self.app = app
        self.limit = limit

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        headers = dict(scope.get("headers") or [])
        length = headers.get(b"content-length")
        too_large = PayloadTooLarge(f"request body over {self.limit} bytes", detail={"limit": self.limit})
        if length is not None:
            try:
                declared = int(length)
            except ValueError:
                await _error_response(BadRequest("invalid Content-Length"))(scope, receive, send)
                return
            if declared > self.limit:
                await _error_response(too_large)(scope, receive, send)
                return
        # Without a Content-Length the body is read here, up to the limit, then replayed to the app.
        chunks: list[bytes] = []
        received = 0
        while True:
            message = await receive()
            if message["type"] != "http.request":
                break
            chunk = message.get("body", b"")
            received += len(chunk)
            if received > self.limit:
                await _error_response(too_large)(scope, receive, send)
                return
            chunks.append(chunk)
            if not message.get("more_body", False):
                break
        body = b"".join(chunks)
        replayed = False

        async def replay() -> Message:
            nonlocal replayed
            if not replayed:
                replayed = True
                return {"type": "http.request", "body": body, "more_body": False}
            return await receive()

        await self.app(scope, replay, send)


def _request_id(request: Request) -> str:
    given = request.headers.get(REQUEST_ID_HEADER, "")
    # accept a caller's id only if it is a sane token, else mint one
    if 0 < len(given) <= 128 and given.replace("-", "").replace("_", "").replace(".", "").isalnum():
        return given
    return uuid.uuid4().hex


def _route_template(request: Request) -> str:
    route = request.scope.get("route")
    return getattr(route, "path", "<unmatched>")


def create_service_app(
    *,
    name: str,
    version: str,
    settings: ServiceSettings,
    routers: Sequence[APIRouter] = (),
    readiness: Sequence[ReadinessCheck] = (),
    startup: Callable[[], Awaitable[None]] | None = None,
    shutdown: Callable[[], Awaitable[None]] | None = None,
    description: str = "",
    internal: bool = True,
    api_token: str | None = None,
) -> FastAPI:
    """`internal`: a service only the stack calls (all but the orchestrator); with
    `settings.internal_token` set, it answers only requests carrying that token. `api_token`: a
    public service's token, needed by every route but /livez and /readyz."""
    configure_logging(name, settings.log_level)
    startup_task = StartupTask(f"{name}-startup", startup) if startup else None
    checks = list(readiness) + ([startup_task.as_check()] if startup_task else [])

    @asynccontextmanager
    async def lifespan(_: FastAPI):
        if startup_task:
            startup_task.start()
        log.info("started", extra={"fields": {"version": version}})
        try:
            yield
        finally:
            if startup_task:
                await startup_task.cancel()
            if shutdown:
                await shutdown()
            log.info("stopped")

    app = FastAPI(title=f"RoboGPT {name}", version=version, description=description, lifespan=lifespan,
                  generate_unique_id_function=operation_ids(name))
    registry = CollectorRegistry()
    ProcessCollector(registry=registry)  # process_cpu_seconds_total, process_resident_memory_bytes, ...
    PlatformCollector(registry=registry)  # python_info
    GCCollector(registry=registry)  # python_gc_objects_collected_total, python_gc_collections_total, ...
    requests_total = Counter(
        "http_requests_total", "HTTP requests", ["method", "route", "status"], registry=registry
    )
    latency = Histogram(
        "http_request_duration_seconds", "HTTP request latency", ["method", "route"], registry=registry,
        buckets=(0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10, 30),
    )
    app.state.metrics_registry = registry  # services add their own collectors here

    app.add_middleware(_BodyLimit, limit=settings.max_body_bytes)  # inside the request context below
    internal_token = settings.internal_token if internal else None
    refuse = _guard(internal_token, api_token)
    _document(app, guarded=lambda path: bool((internal_token and path not in OPEN_PATHS)
                                             or (api_token and path not in PUBLIC_OPEN_PATHS)))

    @app.middleware("http")
    async def request_context(request: Request, call_next: Callable[[Request], Awaitable[Response]]) -> Response:
        rid = _request_id(request)
        token = request_id_var.set(rid)
        start = time.perf_counter()
        try:
            try:
                response = refuse(request) or await call_next(request)
            except Exception as exc:  # an unhandled bug: still the envelope, with this request's id
                known = _known(exc)
                if known is None:
                    log.exception("unhandled error")
                response = _error_response(known or ServiceError("internal error"))
            elapsed = time.perf_counter() - start
            route = _route_template(request)
            response.headers[REQUEST_ID_HEADER] = rid
            requests_total.labels(request.method, route, str(response.status_code)).inc()
            latency.labels(request.method, route).observe(elapsed)
            if request.url.path not in HEALTH_PATHS:
                log.info(
                    "request",
                    extra={"fields": {"method": request.method, "path": request.url.path,
                                      "status": response.status_code, "ms": round(elapsed * 1000, 2)}},
                )
            return response
        finally:
            request_id_var.reset(token)

    @app.exception_handler(ServiceError)
    async def on_service_error(_: Request, exc: ServiceError) -> JSONResponse:
        if exc.status >= 500:
            log.warning("service error", extra={"fields": {"code": exc.code, "message": exc.message}})
        return _error_response(exc)

    @app.exception_handler(RequestValidationError)
    async def on_validation_error(_: Request, exc: RequestValidationError) -> JSONResponse:
        errors = _jsonable_errors(exc.errors())
        if any(e.get("type") == "json_invalid" for e in errors):
            return _error_response(MalformedJSON("request body is not valid JSON", detail=errors))
        from robogpt_shared.kit.errors import InvalidInput  # noqa: PLC0415

        return _error_response(InvalidInput("request does not match the contract", detail=errors))

    @app.exception_handler(StarletteHTTPException)
    async def on_http_error(request: Request, exc: StarletteHTTPException) -> JSONResponse:
        mapped: ServiceError
        if exc.status_code == 404:
            mapped = NotFound(f"no route {request.method} {request.url.path}")
        elif exc.status_code == 405:
            mapped = MethodNotAllowed(f"{request.method} not allowed on {request.url.path}")
        elif exc.status_code == 415:
            mapped = UnsupportedMediaType(str(exc.detail))
        else:
            mapped = BadRequest(str(exc.detail))
            mapped.status = exc.status_code  # type: ignore[misc]  # keep the framework's status
        return _error_response(mapped)

    @app.exception_handler(Exception)
    async def on_unexpected(_: Request, exc: Exception) -> JSONResponse:
        known = _known(exc)
        if known is not None:
            log.warning("dependency down", extra={"fields": {"code": known.code, "type": type(exc).__name__}})
            return _error_response(known)
        log.exception("unhandled error")
        return _error_response(ServiceError("internal error", detail={"type": type(exc).__name__}))

    @app.get("/livez", tags=["health"])
    async def livez() -> dict[str, str]:
        return {"status": "alive", "service": name, "version": version}

    @app.get("/readyz", tags=["health"],
             responses={200: {"model": Readiness, "description": "every check is ok"},
                        503: {"model": Readiness, "description": "not ready: each check's reason"}})
    async def readyz() -> JSONResponse:
        ok, report = await run_checks(checks)
        body: dict[str, Any] = {"status": "ready" if ok else "not_ready", "service": name, "checks": report}
        return JSONResponse(body, status_code=200 if ok else 503)

    @app.get("/metrics", tags=["health"], response_class=Response)
    async def metrics() -> Response:
        return Response(generate_latest(registry), media_type=CONTENT_TYPE_LATEST)

    for router in routers:
        app.include_router(router)
    return app


def _document(app: FastAPI, *, guarded: Callable[[str], bool]) -> None:
    """The app's OpenAPI document, built once on first use, with the kit's error responses in it."""
    build = app.openapi

    def openapi() -> dict[str, Any]:
        if app.openapi_schema is None:
            document_errors(build(), guarded=guarded)  # build() caches the document in app.openapi_schema
        return app.openapi_schema

    app.openapi = openapi  # type: ignore[method-assign]


def _jsonable_errors(errors: Sequence[Any]) -> list[dict[str, Any]]:
    out = []
    for e in errors:
        item = {k: e.get(k) for k in ("type", "loc", "msg")}
        item["loc"] = [str(p) for p in (item["loc"] or [])]
        out.append(item)
    return out
