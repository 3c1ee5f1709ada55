"""NaN, +-Infinity, huge and negative values in every float field of every request body of every
service: NaN and Infinity are a 4xx with the error envelope, nothing is ever a 5xx, and no such
request damages state (every GET on the same resource still answers below 500 afterwards).

Schemathesis makes a valid body per operation (derandomized); the test then walks the operation's
OpenAPI schema for `number` fields (in objects, tuples and lists, optional ones included) and puts
each bad value in each, one at a time. NaN and Infinity travel as the JSON tokens Python writes for
them (`NaN`, `Infinity`), which is what a careless client sends. The simulator's bodies have no
typed float (its floats are inside an uploaded `traj_data`, whose coordinates the `Coord` type of
robogpt_simulator.episode refuses: tests/simulator/test_unseen.py).
"""

from __future__ import annotations

import json
import re
import time
import uuid
from typing import Any

import pytest
import schemathesis
from fastapi import FastAPI
from fastapi.testclient import TestClient
from hypothesis import HealthCheck, given, settings
from schemathesis.generation import GenerationMode

NOT_FINITE = [float("nan"), float("inf"), float("-inf")]
OTHER = [1e308, -1e308, -1.0, 0.0]


def _resolve(schema: dict[str, Any], root: dict[str, Any]) -> dict[str, Any]:
    while "$ref" in schema:
        node: Any = root
        for part in schema["$ref"].lstrip("#/").split("/"):
            node = node[part]
        schema = node
    return schema


def float_paths(schema: dict[str, Any], root: dict[str, Any], depth: int = 0) -> list[list[Any]]:
    """Paths (keys and indices) to every `number` in a body of `schema`; list items at index 0."""
    schema = _resolve(schema, root)
    if depth > 6:
        return []
    if schema.get("type") == "number":
        return [[]]
    out: list[list[Any]] = []
    for alt in schema.get("anyOf", []) + schema.get("oneOf", []) + schema.get("allOf", []):
        out += float_paths(alt, root, depth + 1)
    for key, sub in (schema.get("properties") or {}).items():
        out += [[key, *p] for p in float_paths(sub, root, depth + 1)]
    for i, sub in enumerate(schema.get("prefixItems") or []):
        out += [[("tuple", i, len(schema["prefixItems"])), *p] for p in float_paths(sub, root, depth + 1)]
    if isinstance(schema.get("items"), dict):
        out += [[("list", 0, 1), *p] for p in float_paths(schema["items"], root, depth + 1)]
    return out


def put(body: Any, path: list[Any], value: float) -> Any:
    """`body` with `value` at `path`, building what is missing (other tuple members 0.0)."""
    if not path:
        return value
    head, rest = path[0], path[1:]
    if isinstance(head, tuple):
        _, index, size = head
        items = list(body) if isinstance(body, list) and len(body) >= size else [0.0] * size
        if rest and not isinstance(items[index], dict | list):
            items[index] = {} if isinstance(rest[0], str) else []
        items[index] = put(items[index], rest, value)
        return items
    obj = dict(body) if isinstance(body, dict) else {}
    child = obj.get(head)
    if rest and not isinstance(child, dict | list):
        child = {} if isinstance(rest[0], str) else []
    obj[head] = put(child, rest, value)
    return obj


def check(app: FastAPI, *, examples: int = 2) -> int:
    """Every bad value into every float path of every JSON body; returns the requests sent."""
    sent = 0
    with TestClient(app) as client:
        deadline = time.monotonic() + 180
        while client.get("/readyz").status_code != 200:
            assert time.monotonic() < deadline, client.get("/readyz").json()
            time.sleep(0.1)
        doc = client.get("/openapi.json").json()
        schema = schemathesis.openapi.from_dict(doc)
        gets = [(p, re.findall(r"{(\w+)}", p)) for p, ops in doc["paths"].items() if "get" in ops
                and not p.endswith((".png", "/events", "/stream"))]
        for result in schema.get_all_operations():
            operation = result.ok()
            body_schema = (((doc["paths"][operation.path][operation.method.lower()].get("requestBody") or {})
                            .get("content") or {}).get("application/json") or {}).get("schema")
            paths = float_paths(body_schema, doc) if body_schema else []
            if not paths:
                continue

            @given(case=operation.as_strategy(generation_mode=GenerationMode.POSITIVE))
            @settings(max_examples=examples, deadline=None, derandomize=True,
                      suppress_health_check=list(HealthCheck), database=None)
            def run(case) -> None:
                nonlocal sent
                params = {k: v for k, v in (case.path_parameters or {}).items()}
                for p in paths:
                    for value in NOT_FINITE + OTHER:
                        body = put(case.body, p, value)
                        url = case.formatted_path
                        r = client.request(case.method, url, content=json.dumps(body),
                                           headers={"content-type": "application/json"}, params=case.query)
                        sent += 1
                        where = f"{case.method} {url} {p} = {value}"
                        assert r.status_code < 500, f"{where}: {r.status_code} {r.text[:300]}"
                        if value in NOT_FINITE or value != value:
                            assert 400 <= r.status_code < 500, f"{where} was accepted: {r.text[:300]}"
                            assert r.json()["error"]["code"], where
                        for get_path, names in gets:  # what the request may have stored still reads
                            if set(names) <= set(params):
                                follow = client.get(get_path.format(**params))
                                assert follow.status_code < 500, (f"after {where}: GET {get_path} -> "
                                                                  f"{follow.status_code} {follow.text[:300]}")

            run()
    return sent


def test_float_paths_walks_objects_tuples_lists_and_optionals():
    doc = {"components": {"schemas": {"P": {"properties": {"x": {"type": "number"}}}}}}
    schema = {"properties": {"origin": {"anyOf": [{"prefixItems": [{"type": "number"}, {"type": "number"}]},
                                                  {"type": "null"}]},
                             "pose": {"$ref": "#/components/schemas/P"}, "n": {"type": "integer"},
                             "path": {"items": {"prefixItems": [{"type": "number"}]}}}}
    paths = float_paths(schema, doc)
    assert ["pose", "x"] in paths and len(paths) == 4
    assert put({"n": 1}, paths[0], 7.0) == {"n": 1, "origin": [7.0, 0.0]}
    assert put({}, ["path", ("list", 0, 1), ("tuple", 0, 1)], 2.0) == {"path": [[2.0]]}


def test_perception(redis_url):
    from robogpt_perception.main import create_app
    from robogpt_perception.settings import PerceptionSettings

    app = create_app(PerceptionSettings(redis_url=redis_url, key_prefix=f"ff{uuid.uuid4().hex[:6]}:"))
    assert check(app) > 20


def test_planner():
    from robogpt_planner.main import create_app
    from robogpt_planner.settings import PlannerSettings

    assert check(create_app(PlannerSettings(default_backend="template"))) > 0


@pytest.mark.parametrize("service", ["orchestrator", "replan"])
def test_orchestrator_and_replan(service, redis_url):
    if service == "orchestrator":
        from robogpt_orchestrator.main import create_app
        from robogpt_orchestrator.settings import OrchestratorSettings

        app = create_app(OrchestratorSettings(redis_url=redis_url, redis_prefix=f"ff{uuid.uuid4().hex[:6]}",
                                              check_downstream=False))
    else:
        from robogpt_replan.main import create_app
        from robogpt_replan.settings import ReplanSettings

        app = create_app(ReplanSettings())
    assert check(app) >= 0
