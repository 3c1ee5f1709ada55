"""With ORCHESTRATOR_API_TOKEN set, every route but /livez and /readyz needs the token."""

from __future__ import annotations

import uuid

import pytest
from fastapi.testclient import TestClient

from robogpt_orchestrator.main import create_app
from robogpt_orchestrator.settings import OrchestratorSettings

BODY = {"instruction": "put a mug away", "task": {"kind": "alfred", "trajectory": "valid_seen/pick_and_place_simple-SoapBottle-None-Cabinet-414/trial_T20190908_110131_524518"}}


@pytest.fixture
def client(redis_url):
    settings = OrchestratorSettings(redis_url=redis_url, redis_prefix=f"auth{uuid.uuid4().hex[:6]}",
                                    check_downstream=False, api_token="s3cret")
    with TestClient(create_app(settings)) as c:
        yield c


def test_routes_need_the_token_but_health_checks_do_not(client):
    assert client.get("/livez").status_code == 200
    assert client.get("/readyz").status_code == 200
    for method, path in [("GET", "/episodes"), ("POST", "/episodes"), ("GET", "/episodes/abc"),
                         ("DELETE", "/episodes/abc"), ("GET", "/episodes/abc/events"), ("GET", "/metrics"),
                         ("GET", "/openapi.json")]:
        r = client.request(method, path, json=BODY if method == "POST" else None)
        assert r.status_code == 401, (method, path)
        assert r.json()["error"]["code"] == "unauthorized"
    wrong = client.get("/episodes", headers={"Authorization": "Bearer nope"})
    assert wrong.status_code == 401
    ok = client.post("/episodes", json=BODY, headers={"Authorization": "Bearer s3cret"})
    assert ok.status_code == 202
    episode = ok.json()["episode_id"]
    assert client.get(f"/episodes/{episode}", headers={"X-API-Token": "s3cret"}).status_code == 200
