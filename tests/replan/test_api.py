"""The Re-Plan HTTP API over TestClient: contract, plan rewriting, batch, readiness, bad input."""

from __future__ import annotations

import threading
import time

from fastapi.testclient import TestClient
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from robogpt_shared.contracts.replan import MAX_CANDIDATES
from robogpt_replan.backends.embedding import EmbeddingMatcher
from robogpt_replan.main import create_app
from robogpt_replan.settings import ReplanSettings

PLAN = [{"action": "Navigate", "object": "Knife"}, {"action": "Pickup", "object": "Knife"},
        {"action": "Navigate", "object": "Tomato"}, {"action": "Slice", "object": "Tomato"},
        {"action": "Put", "object": "Knife"}, {"action": "Pickup", "object": "TomatoSliced"},
        {"action": "Navigate", "object": "CoffeeTable"}, {"action": "Put", "object": "TomatoSliced"}]


def code(r) -> str:
    return r.json()["error"]["code"]


def test_replan_rewrites_every_step_of_the_target(client):
    body = {"target": "CoffeeTable", "candidates": [{"object_type": "SideTable", "pixels": 800},
                                                    {"object_type": "Sofa"}, {"object_type": "Television"}],
            "plan": PLAN}
    r = client.post("/replan", json=body)
    assert r.status_code == 200, r.text
    out = r.json()
    assert out["replacement"] == "SideTable" and out["similarity"] >= out["threshold"] == 0.75
    assert out["replaced_steps"] == [6]
    assert out["plan"][6] == {"action": "Navigate", "object": "SideTable"} and out["plan"][:6] == PLAN[:6]
    assert out["strategy"] == "embedding" and out["target_type"] == "CoffeeTable"
    assert r.headers["X-Request-ID"]


def test_sliced_steps_follow_their_parent(client):
    body = {"target": "Knife", "candidates": [{"object_type": "ButterKnife"}], "plan": PLAN}
    out = client.post("/replan", json=body).json()
    assert out["replacement"] == "ButterKnife" and out["replaced_steps"] == [0, 1, 4]
    body = {"target": "Lettuce", "candidates": [{"object_type": "Lettuce"}],
            "plan": [{"action": "Slice", "object": "Lettuce"}, {"action": "Pickup", "object": "LettuceSliced"}]}
    out = client.post("/replan", json=body).json()  # the target itself is there: nothing to rewrite
    assert (out["replacement"], out["similarity"], out["replaced_steps"]) == ("Lettuce", 1.0, [])
    assert out["plan"] == body["plan"]


def test_abstention_leaves_the_plan_unchanged(client):
    body = {"target": "Fork", "candidates": [{"object_type": "Pencil"}, {"object_type": "Knife"}],
            "plan": [{"action": "Navigate", "object": "Fork"}, {"action": "Pickup", "object": "Fork"}]}
    out = client.post("/replan", json=body).json()
    assert out["replacement"] is None and out["replaced_steps"] == []
    assert out["plan"] == body["plan"] and out["similarity"] < 0.75
    assert all(r["fails"][0] == "another kind than Fork: fork" for r in out["ranked"])


def test_free_text_target_and_normalised_candidates(client):
    out = client.post("/replan", json={"target": "trash can", "candidates": [
        {"object_type": "cabinet"}, {"object_type": "garbage can"}]}).json()
    assert out["replacement"] == "GarbageCan" and out["target_type"] is None
    assert {c["object_type"] for c in out["ranked"]} == {"Cabinet", "GarbageCan"}


def test_batch_answers_each_item_and_isolates_errors(client):
    items = [{"target": "couch", "candidates": [{"object_type": "Sofa"}]},
             {"target": "couch", "candidates": [{"object_type": "Spaceship"}]},
             {"target": "Egg", "candidates": [{"object_type": "Potato"}]}]
    r = client.post("/replan/batch", json={"items": items})
    assert r.status_code == 200
    res = r.json()["results"]
    assert res[0]["result"]["replacement"] == "Sofa" and res[0]["error"] is None
    assert res[1]["result"] is None and res[1]["error"]["code"] == "unknown_candidate_type"
    assert res[1]["error"]["status"] == 422
    assert res[2]["result"]["replacement"] is None


def test_bad_input_gets_a_4xx_code_and_the_service_stays_up(client):
    sofa = [{"object_type": "Sofa"}]
    cases = [
        ({"target": "", "candidates": sofa}, 422, "invalid_input"),
        ({"target": "   ", "candidates": sofa}, 422, "invalid_input"),
        ({"target": "x" * 201, "candidates": sofa}, 422, "invalid_input"),
        ({"target": "couch", "candidates": sofa * (MAX_CANDIDATES + 1)}, 422, "invalid_input"),
        ({"target": "couch", "candidates": [{"object_type": "Sofa"}, {"object_type": "Flux capacitor"}]},
         422, "unknown_candidate_type"),
        ({"target": "couch", "candidates": sofa, "threshold": 1.5}, 422, "invalid_input"),
        ({"target": "couch", "candidates": sofa, "threshold": -0.1}, 422, "invalid_input"),
        ({"target": "couch", "candidates": [{"object_type": "Sofa", "pixels": -3}]}, 422, "invalid_input"),
        ({"target": "couch", "candidates": sofa, "colour": "red"}, 422, "invalid_input"),
        ({"target": "couch", "candidates": sofa, "strategy": "oracle"}, 422, "invalid_input"),
        ({"target": "couch", "candidates": sofa, "strategy": "llm"}, 422, "llm_not_configured"),
        ({"target": "couch", "candidates": sofa, "plan": [{"action": "Fly", "object": "Sofa"}]}, 422,
         "invalid_input"),
        ({"target": "couch"}, 422, "invalid_input"),
    ]
    for body, status, want in cases:
        r = client.post("/replan", json=body)
        assert (r.status_code, code(r)) == (status, want), (body, r.text)
    r = client.post("/replan", content=b'{"target": "couch",', headers={"content-type": "application/json"})
    assert (r.status_code, code(r)) == (400, "malformed_json")
    r = client.post("/replan/batch", json={"items": []})
    assert (r.status_code, code(r)) == (422, "invalid_input")
    unknown = client.post("/replan", json=cases[4][0]).json()["error"]
    assert unknown["detail"] == {"unknown": ["Flux capacitor"]}
    assert client.post("/replan", json={"target": "couch", "candidates": sofa}).json()["replacement"] == "Sofa"
    assert client.get("/readyz").status_code == 200


def test_exactly_500_candidates_are_accepted(client):
    body = {"target": "Apple", "candidates": [{"object_type": "Tomato"}] * MAX_CANDIDATES}
    assert client.post("/replan", json=body).status_code == 200


@settings(max_examples=40, deadline=None, suppress_health_check=list(HealthCheck))
@given(target=st.text(max_size=60), candidates=st.lists(st.text(max_size=30), max_size=8),
       threshold=st.one_of(st.none(), st.floats(allow_nan=False, allow_infinity=False)))
def test_arbitrary_input_never_5xx(client, target, candidates, threshold):
    body = {"target": target, "candidates": [{"object_type": c} for c in candidates], "threshold": threshold}
    r = client.post("/replan", json=body)
    assert r.status_code in (200, 422), r.text
    if r.status_code == 200:
        out = r.json()
        assert out["replacement"] is None or out["similarity"] >= out["threshold"]


def test_not_ready_until_the_model_loads():
    """A model that cannot load: /readyz stays 503 and /replan answers 503 model_not_ready."""
    app = create_app(ReplanSettings(model_path="/nonexistent/model"))
    with TestClient(app) as c:
        for _ in range(100):
            report = c.get("/readyz")
            if "startup failed" in report.text:
                break
        assert report.status_code == 503 and report.json()["checks"]["ontology_embeddings"] != "ok"
        r = c.post("/replan", json={"target": "couch", "candidates": [{"object_type": "Sofa"}]})
        assert (r.status_code, code(r)) == (503, "model_not_ready")
        assert c.get("/livez").status_code == 200


def test_openapi_lists_both_routes(client):
    paths = client.get("/openapi.json").json()["paths"]
    assert {"/replan", "/replan/batch"} <= set(paths)


def test_ready_only_after_the_ontology_embeddings_are_cached(service, monkeypatch):
    """While the warm-up runs, /readyz says starting (503) and /replan says model_not_ready."""
    release, entered = threading.Event(), threading.Event()
    warm = EmbeddingMatcher.warm

    def gated_warm(self: EmbeddingMatcher) -> None:
        entered.set()
        release.wait(30)
        warm(self)

    monkeypatch.setattr(EmbeddingMatcher, "warm", gated_warm)
    with TestClient(create_app(ReplanSettings())) as c:
        assert entered.wait(30)
        r = c.get("/readyz")
        assert r.status_code == 503 and r.json()["checks"]["ontology_embeddings"] != "ok"
        body = {"target": "couch", "candidates": [{"object_type": "Sofa"}]}
        assert code(c.post("/replan", json=body)) == "model_not_ready"
        release.set()
        for _ in range(200):
            if c.get("/readyz").status_code == 200:
                break
            time.sleep(0.05)
        assert c.get("/readyz").status_code == 200
        assert c.post("/replan", json=body).json()["replacement"] == "Sofa"
