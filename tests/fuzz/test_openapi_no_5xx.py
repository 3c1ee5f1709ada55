"""Schemathesis over each service's OpenAPI: generated requests (valid and invalid) never get a 5xx.

Bounded: a fixed number of examples per operation, derandomized so a failure reproduces. Each app
runs its real start-up and is ready before fuzzing starts.
"""

from __future__ import annotations

import time
import uuid

import schemathesis
from fastapi import FastAPI
from fastapi.testclient import TestClient
from hypothesis import HealthCheck, given, settings
from hypothesis.errors import Unsatisfiable
from schemathesis.generation import GenerationMode

MAX_EXAMPLES = 25
REQUEST_KWARGS = {"method", "url", "params", "headers", "json", "content", "data", "files"}


def fuzz(app: FastAPI, *, max_examples: int = MAX_EXAMPLES, timeout: float = 180.0) -> int:
    """Fuzz every operation of `app`; returns how many requests were sent."""
    sent = 0
    with TestClient(app) as client:
        deadline = time.monotonic() + timeout
        while client.get("/readyz").status_code != 200:
            assert time.monotonic() < deadline, client.get("/readyz").json()
            time.sleep(0.1)
        schema = schemathesis.openapi.from_dict(client.get("/openapi.json").json())
        for result in schema.get_all_operations():
            operation = result.ok()
            for mode in (GenerationMode.POSITIVE, GenerationMode.NEGATIVE):

                @given(case=operation.as_strategy(generation_mode=mode))
                @settings(max_examples=max_examples, deadline=None, derandomize=True,
                          suppress_health_check=list(HealthCheck), database=None)
                def run(case) -> None:
                    nonlocal sent
                    sent += 1
                    kwargs = case.as_transport_kwargs(base_url="http://testserver")
                    if isinstance(kwargs.get("data"), str | bytes):
                        kwargs["content"] = kwargs.pop("data")
                    response = client.request(**{k: v for k, v in kwargs.items() if k in REQUEST_KWARGS})
                    assert response.status_code < 500, (
                        f"{case.method} {case.formatted_path} {case.body!r:.300} -> {response.status_code}: "
                        f"{response.text[:500]}"
                    )
                    if response.status_code >= 400:
                        assert response.json()["error"]["code"]

                try:
                    run()
                except Unsatisfiable:
                    assert mode is GenerationMode.NEGATIVE  # nothing to break in an operation without inputs
    return sent


def test_orchestrator_no_5xx(redis_url):
    from robogpt_orchestrator.main import create_app
    from robogpt_orchestrator.settings import OrchestratorSettings

    app = create_app(OrchestratorSettings(redis_url=redis_url, redis_prefix=f"fz{uuid.uuid4().hex[:6]}",
                                          check_downstream=False))
    assert fuzz(app) > 100


def test_planner_no_5xx():
    from robogpt_planner.main import create_app
    from robogpt_planner.settings import PlannerSettings

    assert fuzz(create_app(PlannerSettings(default_backend="template"))) > 50


def test_perception_no_5xx(redis_url):
    from robogpt_perception.main import create_app
    from robogpt_perception.settings import PerceptionSettings

    app = create_app(PerceptionSettings(redis_url=redis_url, key_prefix=f"fz{uuid.uuid4().hex[:6]}:"))
    assert fuzz(app, max_examples=15) > 50


def test_simulator_no_5xx():
    from robogpt_simulator.main import create_app
    from robogpt_simulator.settings import SimulatorSettings

    assert fuzz(create_app(SimulatorSettings()), max_examples=15) > 50
