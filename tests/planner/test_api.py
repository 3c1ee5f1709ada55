"""The planner service over HTTP (TestClient): contract, backends, bad input, batch."""

import time

import pytest
from fastapi.testclient import TestClient
from robogpt_planner.main import create_app
from robogpt_planner.settings import PlannerSettings

from tests.support.ready import ready_client

SOAP = "Put a clean bar of soap in the tub."


def test_plan_answers_the_contract(client):
    r = client.post("/plan", json={"instruction": SOAP})
    assert r.status_code == 200, r.text
    body = r.json()
    assert set(body) == {"subgoals", "plan", "backend", "model", "latency_ms"}
    assert body["backend"] == "template" and body["model"].startswith("template-tfidf-svm@")
    assert [f"{s['action']} {s['object']}" for s in body["plan"]][:4] == [
        "Navigate SoapBar", "Pickup SoapBar", "Navigate SinkBasin", "Put SoapBar",
    ]
    assert body["subgoals"][0] == "find a soap bar" and len(body["subgoals"]) == len(body["plan"])
    assert 0 <= body["latency_ms"] < 1000
    assert r.headers["X-Request-ID"]


def test_prefix_changes_the_plan(client):
    body = {"instruction": "Put a heated egg on the counter.", "prefix": "There is a stove and no microwave."}
    steps = [f"{s['action']} {s['object']}" for s in client.post("/plan", json=body).json()["plan"]]
    assert "Navigate StoveBurner" in steps and "Navigate Microwave" not in steps


def error(r, status, code):
    assert r.status_code == status, r.text
    assert r.json()["error"]["code"] == code, r.json()
    assert r.json()["error"]["message"]


def test_bad_input_is_a_4xx_with_a_code(client):
    error(client.post("/plan", json={"instruction": ""}), 422, "invalid_input")
    error(client.post("/plan", json={"instruction": "   \n\t"}), 422, "invalid_input")
    error(client.post("/plan", json={"instruction": "a" * 2001}), 422, "invalid_input")
    error(client.post("/plan", json={"instruction": 42}), 422, "invalid_input")
    error(client.post("/plan", json={"instruction": ["put", "it"]}), 422, "invalid_input")
    error(client.post("/plan", json={"instruction": SOAP, "colour": "red"}), 422, "invalid_input")
    error(client.post("/plan", json={"instruction": SOAP, "options": {"beam": 4}}), 422, "invalid_input")
    error(client.post("/plan", json={}), 422, "invalid_input")
    error(client.post("/plan", content=b"{not json", headers={"content-type": "application/json"}), 400,
          "malformed_json")
    error(client.post("/plan", json={"instruction": SOAP, "backend": "gpt9"}), 422, "unknown_backend")
    # the service is still up and planning
    assert client.post("/plan", json={"instruction": SOAP}).status_code == 200


def test_2000_characters_is_accepted(client):
    text = (SOAP + " ") * (2000 // (len(SOAP) + 1))
    assert client.post("/plan", json={"instruction": text[:2000]}).status_code == 200


def test_batch_plans_many_and_isolates_failures(client):
    items = [{"instruction": SOAP}, {"instruction": "Put two pencils in the drawer."},
             {"instruction": "§§§ ¶¶¶"}, {"instruction": SOAP, "backend": "gpt9"}]
    r = client.post("/plan/batch", json={"items": items})
    assert r.status_code == 200, r.text
    results = r.json()["results"]
    assert len(results) == 4
    assert results[0]["result"]["plan"] == client.post("/plan", json=items[0]).json()["plan"]
    assert [f"{s['action']} {s['object']}" for s in results[1]["result"]["plan"]].count("Put Pencil") == 2
    assert results[2]["error"]["code"] == "unplannable_instruction" and results[2]["result"] is None
    assert results[3]["error"] == {"code": "unknown_backend", "message": "unknown backend 'gpt9'", "status": 422}
    error(client.post("/plan/batch", json={"items": []}), 422, "invalid_input")
    error(client.post("/plan/batch", json={"items": [{"instruction": ""}]}), 422, "invalid_input")
    error(client.post("/plan/batch", json={"items": [{"instruction": SOAP}] * 257}), 422, "invalid_input")


def test_backends_and_readiness(client):
    assert client.get("/readyz").status_code == 200
    backends = {b["name"]: b for b in client.get("/backends").json()["backends"]}
    assert backends["template"]["ready"] and backends["template"]["default"]


def test_missing_robo_weights_fall_back_to_template(tmp_path):
    """Default `robo` that cannot be built or warmed: requests without a backend go to template."""
    settings = PlannerSettings(backends=["template"], default_backend="robo")
    c = ready_client(create_app(settings))
    try:
        assert c.post("/plan", json={"instruction": SOAP}).json()["backend"] == "template"
    finally:
        c.__exit__(None, None, None)


def test_broken_template_parameters_mean_not_ready(tmp_path):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not an npz")
    settings = PlannerSettings(backends=["template"], default_backend="template",
                               template_goal_model=bad, template_steps_model=bad)
    with TestClient(create_app(settings)) as c:
        for _ in range(100):
            if "not loadable" in str(c.get("/readyz").json()):
                break
            time.sleep(0.02)
        assert c.get("/readyz").status_code == 503
        assert c.get("/livez").status_code == 200
        error(c.post("/plan", json={"instruction": SOAP}), 503, "backend_unavailable")


def _registry_with(**requires):
    """The real entries, with `requires` of some replaced (a module that is not installed here)."""
    from robogpt_planner.registry import BACKENDS
    from robogpt_shared.kit.registry import Registry

    reg = Registry("planner")
    for e in BACKENDS:
        reg.register(e.name, e.target, requires=requires.get(e.name, e.requires), summary=e.summary)
    return reg


def test_backend_whose_modules_are_missing_is_listed_not_ready_and_answers_503(monkeypatch):
    from robogpt_planner import registry

    monkeypatch.setattr(registry, "BACKENDS", _registry_with(hf=("robogpt_no_such_module",)))
    settings = PlannerSettings(backends=["template", "hf"], default_backend="template")
    c = ready_client(create_app(settings))
    try:
        info = {b["name"]: b for b in c.get("/backends").json()["backends"]}
        assert list(info) == ["template", "hf"]
        assert info["hf"]["ready"] is False and info["hf"]["default"] is False
        assert info["hf"]["detail"] == "not installed: robogpt_no_such_module"
        r = c.post("/plan", json={"instruction": SOAP, "backend": "hf"})
        error(r, 503, "backend_unavailable")
        assert "not installed: robogpt_no_such_module" in r.json()["error"]["message"]
        batch = c.post("/plan/batch", json={"items": [{"instruction": SOAP}], "backend": "hf"}).json()
        assert batch["results"][0]["error"]["code"] == "backend_unavailable"
        assert c.post("/plan", json={"instruction": SOAP}).status_code == 200
    finally:
        c.__exit__(None, None, None)


def test_missing_default_backend_falls_back_to_template(monkeypatch):
    from robogpt_planner import registry

    monkeypatch.setattr(registry, "BACKENDS", _registry_with(robo=("robogpt_no_such_module",)))
    c = ready_client(create_app(PlannerSettings(backends=["robo", "template"], default_backend="robo")))
    try:
        info = {b["name"]: b for b in c.get("/backends").json()["backends"]}
        assert info["robo"]["ready"] is False and "robogpt_no_such_module" in info["robo"]["detail"]
        assert info["template"]["default"] is True
        assert c.post("/plan", json={"instruction": SOAP}).json()["backend"] == "template"
    finally:
        c.__exit__(None, None, None)


def test_backend_that_fails_to_import_is_listed_with_the_error():
    from robogpt_planner.registry import MissingBackend, build_backends
    from robogpt_shared.kit.registry import Registry

    reg = Registry("planner")
    reg.register("template", "robogpt_planner.backends.template:create")
    reg.register("hf", "robogpt_no_such_package.backend:create")
    backends = build_backends(PlannerSettings(backends=["template", "hf"]), reg)
    assert list(backends) == ["template", "hf"]
    assert isinstance(backends["hf"], MissingBackend) and not backends["hf"].is_ready()
    assert "robogpt_no_such_package" in backends["hf"].not_ready_reason()


def test_unknown_backend_name_in_settings_is_a_startup_error():
    with pytest.raises(ValueError, match="unknown backends"):
        create_app(PlannerSettings(backends=["template", "nope"]))


def test_metrics_count_plans_by_backend_and_outcome(client):
    client.post("/plan", json={"instruction": SOAP})
    client.post("/plan", json={"instruction": "§§§ ¶¶¶"})
    text = client.get("/metrics").text
    assert 'planner_plans_total{backend="template",outcome="ok"}' in text
    assert 'planner_plans_total{backend="template",outcome="unplannable_instruction"}' in text
    assert "planner_backend_seconds_bucket" in text
