"""Every service's OpenAPI document: the error envelope on every 4xx / 5xx response, stable and unique
operation ids (`<service>_<function>`), and one example per request body that its model accepts.

The apps are built as `robogpt up` builds them (`create_app()` of each service), never started: the
document needs no Redis and no model.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
from typing import Any

import pytest
from fastapi import APIRouter, FastAPI
from fastapi.routing import APIRoute
from fastapi.testclient import TestClient

import robogpt_shared.contracts as contracts_pkg
from robogpt_shared.contracts.base import Contract
from robogpt_shared.kit.app import create_service_app
from robogpt_shared.kit.openapi import ErrorEnvelope
from robogpt_shared.kit.settings import ServiceSettings

SERVICES = ("orchestrator", "perception", "planner", "replan", "simulator")
ENVELOPE = {"$ref": "#/components/schemas/ErrorEnvelope"}
READINESS = {"$ref": "#/components/schemas/Readiness"}

# The ids clients and generated SDKs are written against: a change here is a reviewed API change
# (a new route adds its own id; these must stay as they are).
OPERATION_IDS = {
    "orchestrator": {
        "GET /livez": "orchestrator_livez", "GET /readyz": "orchestrator_readyz",
        "GET /metrics": "orchestrator_metrics",
        "POST /episodes": "orchestrator_create_episode", "GET /episodes": "orchestrator_list_episodes",
        "GET /episodes/{episode_id}": "orchestrator_get_episode",
        "DELETE /episodes/{episode_id}": "orchestrator_cancel_episode",
        "GET /episodes/{episode_id}/events": "orchestrator_episode_events",
        "GET /episodes/{episode_id}/replay": "orchestrator_episode_replay",
        "GET /episodes/{episode_id}/frames/{k}": "orchestrator_episode_frame",
        "GET /episodes/{episode_id}/frames/{k}/{view}.png": "orchestrator_episode_frame_png",
        "GET /evaluations": "orchestrator_list_evaluations",
        "GET /evaluations/{name}": "orchestrator_get_evaluation",
        "GET /evaluations/{name}/table.png": "orchestrator_evaluation_chart",
        "GET /evaluations/{name}/episodes/{index}/replay": "orchestrator_evaluation_replay",
        "GET /evaluations/{name}/episodes/{index}/frames/{k}": "orchestrator_evaluation_frame",
        "GET /evaluations/{name}/episodes/{index}/frames/{k}/{view}.png": "orchestrator_evaluation_frame_png",
    },
    "perception": {
        "GET /livez": "perception_livez", "GET /readyz": "perception_readyz", "GET /metrics": "perception_metrics",
        "GET /backends": "perception_backends",
        "POST /episodes/{episode_id}/map": "perception_create_map",
        "GET /episodes/{episode_id}/map": "perception_get_map",
        "DELETE /episodes/{episode_id}/map": "perception_delete_map",
        "POST /episodes/{episode_id}/frames": "perception_post_frame",
    },
    "planner": {
        "GET /livez": "planner_livez", "GET /readyz": "planner_readyz", "GET /metrics": "planner_metrics",
        "POST /plan": "planner_plan", "POST /plan/batch": "planner_plan_batch", "GET /backends": "planner_backends",
    },
    "replan": {
        "GET /livez": "replan_livez", "GET /readyz": "replan_readyz", "GET /metrics": "replan_metrics",
        "POST /replan": "replan_replan", "POST /replan/batch": "replan_replan_batch",
        "GET /backends": "replan_backends",
    },
    "simulator": {
        "GET /livez": "simulator_livez", "GET /readyz": "simulator_readyz", "GET /metrics": "simulator_metrics",
        "POST /episodes": "simulator_reset", "POST /episodes/{episode_id}/step": "simulator_step",
        "GET /episodes/{episode_id}/state": "simulator_state", "GET /episodes/{episode_id}/goal": "simulator_goal",
        "GET /episodes/{episode_id}/topdown.png": "simulator_topdown",
        "DELETE /episodes/{episode_id}": "simulator_close",
        "GET /trajectories/{split}": "simulator_trajectories", "GET /backends": "simulator_backends",
    },
}


def build_app(service: str) -> FastAPI:
    main = importlib.import_module(f"robogpt_{service}.main")
    if service == "orchestrator":
        from robogpt_orchestrator.settings import OrchestratorSettings

        return main.create_app(OrchestratorSettings(check_downstream=False))
    if service == "planner":
        from robogpt_planner.settings import PlannerSettings

        return main.create_app(PlannerSettings(default_backend="template"))
    return main.create_app()


@pytest.fixture(scope="module")
def apps() -> dict[str, FastAPI]:
    return {service: build_app(service) for service in SERVICES}


@pytest.fixture(scope="module")
def docs(apps) -> dict[str, dict[str, Any]]:
    return {service: app.openapi() for service, app in apps.items()}


def operations(doc: dict[str, Any]):
    for path, ops in doc["paths"].items():
        for method, op in ops.items():
            yield f"{method.upper()} {path}", op


def contract_models() -> dict[str, type[Contract]]:
    found: dict[str, type[Contract]] = {}
    for info in pkgutil.iter_modules(contracts_pkg.__path__):
        module = importlib.import_module(f"{contracts_pkg.__name__}.{info.name}")
        for _, obj in inspect.getmembers(module, inspect.isclass):
            if issubclass(obj, Contract) and obj.__module__ == module.__name__:
                found[obj.__name__] = obj
    return found


def request_models(docs: dict[str, dict[str, Any]]) -> dict[str, type[Contract]]:
    """The contracts that are a route's JSON request body, by component name."""
    models = contract_models()
    out = {}
    for doc in docs.values():
        for where, op in operations(doc):
            schema = ((op.get("requestBody") or {}).get("content") or {}).get("application/json", {}).get("schema")
            if schema:
                name = schema["$ref"].rsplit("/", 1)[1]
                assert name in models, f"{where}: body {name} is not a contract of robogpt_shared.contracts"
                out[name] = models[name]
    return out


def test_request_bodies_are_the_known_contracts(docs):
    assert set(request_models(docs)) == {
        "CreateEpisodeRequest", "CreateMapRequest", "FrameRequest", "PlanRequest", "PlanBatchRequest",
        "ReplanRequest", "ReplanBatchRequest", "ResetRequest", "StepRequest"}


def test_every_request_model_has_an_example_its_model_accepts(docs):
    for name, model in request_models(docs).items():
        examples = model.model_json_schema().get("examples")
        assert examples, f"{name} has no json_schema_extra example"
        for example in examples:
            model.model_validate(example)  # raises if the example is not a valid request
        assert model.model_config["extra"] == "forbid", name  # the examples did not undo the base config
        assert model.model_config["allow_inf_nan"] is False, name
        for doc in docs.values():  # and the served document carries it
            if name in doc["components"]["schemas"]:
                assert doc["components"]["schemas"][name]["examples"] == examples


def test_every_error_response_carries_the_envelope(docs):
    for service, doc in docs.items():
        for where, op in operations(doc):
            errors = {status: r for status, r in op["responses"].items() if status[:1] in "45"}
            assert "500" in errors, f"{service} {where}"
            if op.get("requestBody"):
                assert {"400", "413", "422"} <= set(errors), f"{service} {where}"
            for status, response in errors.items():
                schema = response["content"]["application/json"]["schema"]
                expected = READINESS if (where, status) == ("GET /readyz", "503") else ENVELOPE
                assert schema == expected, f"{service} {where} {status}: {schema}"
                assert response["description"], f"{service} {where} {status}"
        schemas = doc["components"]["schemas"]
        assert "HTTPValidationError" not in schemas and "ValidationError" not in schemas, service
        assert schemas["ErrorEnvelope"]["properties"]["error"] == {"$ref": "#/components/schemas/ErrorBody"}
        assert set(schemas["ErrorBody"]["required"]) == {"code", "message", "detail", "request_id"}


def test_operation_ids_are_unique_and_stable(apps, docs):
    for service, doc in docs.items():
        ids = {where: op["operationId"] for where, op in operations(doc)}
        assert len(set(ids.values())) == len(ids), f"{service}: duplicate operation ids"
        assert OPERATION_IDS[service].items() <= ids.items(), f"{service}: {ids}"
        for route in apps[service].routes:  # every id is the service and the route's function, not its path
            if isinstance(route, APIRoute) and route.include_in_schema:
                for method in route.methods:
                    assert ids[f"{method} {route.path}"] == f"{service}_{route.name}", (service, route.path)
    again = build_app("planner").openapi()  # a second app: the same ids
    assert {w: op["operationId"] for w, op in operations(again)} == {
        w: op["operationId"] for w, op in operations(docs["planner"])}


def test_envelope_example_is_an_envelope():
    for example in ErrorEnvelope.model_json_schema()["examples"]:
        ErrorEnvelope.model_validate(example)


class Echo(Contract):
    text: str


def kit_app(internal_token: str | None = None) -> FastAPI:
    router = APIRouter()

    @router.post("/echo")
    async def echo(body: Echo) -> Echo:
        if body.text == "boom":
            raise RuntimeError("unexpected")
        return body

    settings = ServiceSettings(max_body_bytes=64).model_copy(update={"internal_token": internal_token})
    return create_service_app(name="test", version="0", settings=settings, routers=[router])


def test_what_is_sent_is_the_documented_envelope():
    with TestClient(kit_app(), raise_server_exceptions=False) as client:
        answers = {
            422: client.post("/echo", json={"text": 1}),
            400: client.post("/echo", content=b"{not json", headers={"content-type": "application/json"}),
            413: client.post("/echo", json={"text": "x" * 100}),
            404: client.get("/nowhere"),
            500: client.post("/echo", json={"text": "boom"}),
        }
        doc = client.get("/openapi.json").json()
    for status, response in answers.items():
        assert response.status_code == status, response.text
        ErrorEnvelope.model_validate(response.json())  # the model forbids any key it does not name
    assert set(doc["paths"]["/echo"]["post"]["responses"]) == {"200", "400", "413", "422", "500"}
    assert doc["paths"]["/echo"]["post"]["operationId"] == "test_echo"


def test_unauthorized_is_documented_where_the_token_is_needed():
    doc = kit_app(internal_token="s" * 24).openapi()
    assert doc["paths"]["/echo"]["post"]["responses"]["401"]["content"]["application/json"]["schema"] == ENVELOPE
    assert "401" not in doc["paths"]["/livez"]["get"]["responses"]
    assert "401" not in kit_app().openapi()["paths"]["/echo"]["post"]["responses"]
