"""One error hierarchy for every service.

Service code raises a subclass of `ServiceError`; the app's handler turns it into the envelope
`{"error": {"code", "message", "detail", "request_id"}}` and the typed client turns the envelope
back into the same class (looked up by `code` in the registry below).
"""

from __future__ import annotations

from typing import Any, ClassVar

_REGISTRY: dict[str, type[ServiceError]] = {}


class ServiceError(Exception):
    """Base of every error a service raises on purpose."""

    code: ClassVar[str] = "internal_error"
    status: ClassVar[int] = 500
    retry_after: int | None = None  # seconds; sent as Retry-After (a 503 that will pass)

    def __init__(self, message: str, *, detail: Any = None, code: str | None = None,
                 retry_after: int | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.detail = detail
        if code is not None:
            self.code = code  # an instance may narrow its class's code
        if retry_after is not None:
            self.retry_after = max(1, int(retry_after))

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if "code" in cls.__dict__:
            known = _REGISTRY.setdefault(cls.code, cls)
            if known is not cls:
                raise TypeError(f"error code {cls.code!r} is taken by {known.__module__}.{known.__qualname__}")

    def envelope(self, request_id: str | None) -> dict[str, Any]:
        return {
            "error": {
                "code": self.code,
                "message": self.message,
                "detail": self.detail,
                "request_id": request_id,
            }
        }


_REGISTRY[ServiceError.code] = ServiceError


def error_class_for(code: str, status: int) -> type[ServiceError]:
    """The registered class for `code`, else the generic class for the HTTP status."""
    if code in _REGISTRY:
        return _REGISTRY[code]
    for cls in (BadRequest, NotFound, Conflict, PayloadTooLarge, InvalidInput, Unavailable, UpstreamError):
        if cls.status == status:
            return cls
    return ServiceError


class BadRequest(ServiceError):
    code = "bad_request"
    status = 400


class Unauthorized(ServiceError):
    code = "unauthorized"
    status = 401


class NotFound(ServiceError):
    code = "not_found"
    status = 404


class MethodNotAllowed(ServiceError):
    code = "method_not_allowed"
    status = 405


class Conflict(ServiceError):
    code = "conflict"
    status = 409


class PayloadTooLarge(ServiceError):
    code = "payload_too_large"
    status = 413


class UnsupportedMediaType(ServiceError):
    code = "unsupported_media_type"
    status = 415


class InvalidInput(ServiceError):
    """The request parsed but its content is not acceptable (validation)."""

    code = "invalid_input"
    status = 422


class MalformedJSON(ServiceError):
    code = "malformed_json"
    status = 400


class UpstreamError(ServiceError):
    """A downstream service answered with garbage or a 5xx."""

    code = "upstream_error"
    status = 502


class Unavailable(ServiceError):
    """Not ready yet, or a dependency is down; retrying later may work."""

    code = "unavailable"
    status = 503
    retry_after = 1


class Timeout(ServiceError):
    code = "timeout"
    status = 504
