"""The openai backend against a local fake OpenAI-compatible server."""

import socket

import pytest
from robogpt_planner.main import create_app
from robogpt_planner.settings import PlannerSettings
from robogpt_planner.subgoal_text import subgoals
from robogpt_shared.plan import Goal, TaskType, expand

from tests.planner.fake_openai import FakeOpenAI
from tests.support.ready import ready_client

HEAT = "Put a warm slice of apple on the table."
HEAT_PLAN = expand(Goal(TaskType.PICK_HEAT_THEN_PLACE, "Apple", "DiningTable", sliced=True))


@pytest.fixture(scope="module")
def fake():
    with FakeOpenAI() as server:
        server.answers[HEAT] = subgoals(HEAT_PLAN)
        server.answers["Grab the butter knife and put it in the microwave."] = [
            "find a butter knife", "grab the butter knife", "put it in the microwave"]
        yield server


@pytest.fixture(scope="module")
def client(fake):
    settings = PlannerSettings(backends=["template", "openai"], default_backend="template",
                               openai_base_url=fake.base_url, openai_model="fake-llama", match_embeddings=False)
    c = ready_client(create_app(settings))
    yield c
    c.__exit__(None, None, None)


@pytest.fixture(autouse=True)
def reset(fake):
    fake.mode = "ok"
    fake.requests.clear()


def post(client, instruction, **kw):
    return client.post("/plan", json={"instruction": instruction, "backend": "openai", **kw})


def test_plan_through_the_server_with_json_schema(client, fake):
    r = post(client, HEAT, options={"temperature": 0.2, "max_new_tokens": 300})
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["backend"] == "openai" and body["model"] == "fake-llama"
    assert [f"{s['action']} {s['object']}" for s in body["plan"]] == [s.text for s in HEAT_PLAN]
    sent = fake.bodies[-1]
    assert sent["response_format"]["type"] == "json_schema"
    assert sent["response_format"]["json_schema"]["schema"]["required"] == ["subgoals"]
    assert sent["temperature"] == 0.2 and sent["max_tokens"] == 300 and sent["model"] == "fake-llama"
    assert sent["messages"][0]["role"] == "system" and HEAT in sent["messages"][-1]["content"]


def test_free_text_subgoals_are_matched(client):
    r = post(client, "Grab the butter knife and put it in the microwave.")
    assert [f"{s['action']} {s['object']}" for s in r.json()["plan"]] == [
        "Navigate ButterKnife", "Pickup ButterKnife", "Navigate Microwave", "Open Microwave", "Put ButterKnife",
        "Close Microwave",
    ]
    assert r.json()["subgoals"][1] == "grab the butter knife"


def test_server_without_json_schema_falls_back_to_text(client, fake):
    fake.mode = "no_schema"
    r = post(client, HEAT)
    assert r.status_code == 200, r.text
    assert len(r.json()["plan"]) == len(HEAT_PLAN)
    assert "response_format" not in fake.bodies[-1]


def test_unknown_object_is_a_clear_422(client):
    r = post(client, "Put the banana in the fruit bowl.")  # the fake answers "find a banana"
    assert r.status_code == 422 and r.json()["error"]["code"] == "unplannable_instruction"
    assert "banana" in r.json()["error"]["message"]


@pytest.mark.parametrize(("mode", "status", "code"), [
    ("garbage", 502, "invalid_model_output"),
    ("not_completion", 502, "invalid_model_output"),
    ("http500", 503, "backend_unavailable"),
])
def test_broken_server_answers(client, fake, mode, status, code):
    fake.mode = mode
    r = post(client, HEAT)
    assert (r.status_code, r.json()["error"]["code"]) == (status, code), r.text
    fake.mode = "ok"
    assert post(client, HEAT).status_code == 200  # the service is still up


def test_batch_through_the_server(client):
    items = [{"instruction": HEAT}, {"instruction": "Put the banana in the fruit bowl."}]
    r = client.post("/plan/batch", json={"items": items, "backend": "openai"})
    results = r.json()["results"]
    assert len(results[0]["result"]["plan"]) == len(HEAT_PLAN)
    assert results[1]["error"]["code"] == "unplannable_instruction"


def test_server_down_is_503():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]  # nothing listens here
    settings = PlannerSettings(backends=["template", "openai"], default_backend="template",
                               openai_base_url=f"http://127.0.0.1:{port}/v1", match_embeddings=False)
    c = ready_client(create_app(settings))
    try:
        r = post(c, HEAT)
        assert r.status_code == 503 and r.json()["error"]["code"] == "backend_unavailable"
        assert "unreachable" in r.json()["error"]["message"]
        assert c.post("/plan", json={"instruction": HEAT}).status_code == 200
    finally:
        c.__exit__(None, None, None)


def test_unconfigured_openai_is_503(client):
    settings = PlannerSettings(backends=["template", "openai"], default_backend="template", match_embeddings=False)
    c = ready_client(create_app(settings))
    try:
        r = post(c, HEAT)
        assert r.status_code == 503 and "PLANNER_OPENAI_BASE_URL" in r.json()["error"]["message"]
    finally:
        c.__exit__(None, None, None)
