"""What every service's OpenAPI document says the same way: the error envelope on every 4xx / 5xx
response, `<service>_<function>` operation ids, and the readiness report of /readyz.

`create_service_app` installs both: `operation_ids(name)` as FastAPI's `generate_unique_id_function`
and `document_errors(...)` over the generated document (once, when /openapi.json is first asked for).
"""

from __future__ import annotations

import copy
import json
from collections.abc import Callable
from typing import Any, Literal

from fastapi.routing import APIRoute
from pydantic import BaseModel, ConfigDict, Field

SCHEMAS = "#/components/schemas/"
VALIDATION_SCHEMAS = ("HTTPValidationError", "ValidationError")  # FastAPI's 422 body, which we never send


class ErrorBody(BaseModel):
    """What went wrong: `code` is stable and machine-readable (the typed clients map it back to the
    error class), `message` is for people."""

    model_config = ConfigDict(extra="forbid")

    code: str = Field(description="e.g. invalid_input, not_found, unavailable, or a service's own code "
                                  "(unknown_backend, episode_not_found, ...)")
    message: str
    detail: Any = Field(description="structured context (for invalid_input: the validation errors); null when none")
    request_id: str | None = Field(description="the request's X-Request-ID (the caller's, or one minted for it)")


class ErrorEnvelope(BaseModel):
    """The body of every 4xx / 5xx answer of every service."""

    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={"examples": [{"error": {
            "code": "invalid_input", "message": "request does not match the contract",
            "detail": [{"type": "missing", "loc": ["body", "instruction"], "msg": "Field required"}],
            "request_id": "3f2c9a4e0b7d4c1e9a8f6b5d4c3b2a10"}}]},
    )

    error: ErrorBody


class Readiness(BaseModel):
    """`GET /readyz`: 200 when every check is `ok`, else 503 with the same body (not an error envelope:
    a load balancer's answer, each check's reason beside its name)."""

    status: Literal["ready", "not_ready"]
    service: str
    checks: dict[str, str] = Field(description="check name -> `ok`, or why it is not ready")


def operation_ids(service: str) -> Callable[[APIRoute], str]:
    """FastAPI's `generate_unique_id_function`: `<service>_<route name>` (the endpoint function's name),
    so an id changes only when a route's function is renamed, never with its path."""

    def generate(route: APIRoute) -> str:
        base = f"{service}_{route.name}"
        methods = sorted(route.methods or ())
        return base if len(methods) <= 1 else f"{base}_{methods[0].lower()}"  # one route, many methods

    return generate


# status -> the description of an answer every route of a kind can give (the kit's own handlers)
ANY_ROUTE = {"500": "internal_error: an unexpected failure (the envelope carries the request id to look up in the logs)"}
WITH_INPUT = {"422": "invalid_input: the request does not match the contract (detail: the validation errors), "
                     "or a service's own 422 code"}
WITH_BODY = {"400": "malformed_json: the body is not valid JSON",
             "413": "payload_too_large: the body is over the service's limit (detail.limit bytes)"}
GUARDED = {"401": "unauthorized: the internal token (X-Internal-Token) or the API token (Authorization: "
                  "Bearer, or X-API-Token) is missing or wrong"}


def _ref(name: str) -> dict[str, str]:
    return {"$ref": SCHEMAS + name}


def _models(*models: type[BaseModel]) -> dict[str, Any]:
    """JSON schemas of `models` and the models they nest, keyed by component name."""
    out: dict[str, Any] = {}
    for model in models:
        schema = model.model_json_schema(ref_template=SCHEMAS + "{model}", mode="serialization")
        out.update(schema.pop("$defs", {}))
        out[model.__name__] = schema
    return out


def _documented(response: dict[str, Any]) -> bool:
    """Whether a response already names a body of its own (not FastAPI's validation error)."""
    for media in (response.get("content") or {}).values():
        schema = (media or {}).get("schema")
        if schema and schema != _ref("HTTPValidationError"):
            return True
    return False


def document_errors(doc: dict[str, Any], *, guarded: Callable[[str], bool] = lambda _: False) -> dict[str, Any]:
    """Put `ErrorEnvelope` on every 4xx / 5xx response of every operation of `doc` (in place), and add
    the answers the kit gives on any route: 500; 422 where there is input; 400 and 413 where there is a
    JSON body; 401 where `guarded(path)`. A response that documents a body of its own keeps it (/readyz's
    503). FastAPI's HTTPValidationError, never sent, leaves the document."""
    components = doc.setdefault("components", {}).setdefault("schemas", {})
    for name, schema in _models(ErrorEnvelope, Readiness).items():
        if components.setdefault(name, schema) != schema:
            raise ValueError(f"a service model is named {name}, as the kit's own: rename it")
    envelope = {"application/json": {"schema": _ref("ErrorEnvelope")}}
    for path, operations in (doc.get("paths") or {}).items():
        for op in operations.values():
            if not isinstance(op, dict) or "responses" not in op:
                continue
            responses = op["responses"]
            adds = dict(ANY_ROUTE)
            if op.get("parameters") or op.get("requestBody"):
                adds.update(WITH_INPUT)
            if "application/json" in ((op.get("requestBody") or {}).get("content") or {}):
                adds.update(WITH_BODY)
            if guarded(path):
                adds.update(GUARDED)
            for status, description in adds.items():
                responses.setdefault(status, {"description": description})
                if responses[status].get("description") in (None, "", "Validation Error"):
                    responses[status]["description"] = description
            for status, response in responses.items():
                if status[:1] in ("4", "5") and not _documented(response):
                    response["content"] = copy.deepcopy(envelope)
            op["responses"] = dict(sorted(responses.items()))
    for name in VALIDATION_SCHEMAS:  # HTTPValidationError first: it is what refers to ValidationError
        if json.dumps(_ref(name)) not in json.dumps(doc):
            components.pop(name, None)
    return doc
