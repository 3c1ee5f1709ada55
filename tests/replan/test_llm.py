"""The LLM strategy against a fake OpenAI-compatible server on loopback."""

from __future__ import annotations

import socket
from collections.abc import Iterator

import pytest
from fastapi.testclient import TestClient

from robogpt_replan.backends.llm import parse_choice
from robogpt_replan.main import create_app
from robogpt_replan.settings import ReplanSettings
from robogpt_shared.contracts.replan import LLMBadResponse
from tests.support.ready import ready_client
from tests.replan.fake_openai import FakeOpenAI

BODY = {"target": "CoffeeTable", "candidates": [{"object_type": "SideTable"}, {"object_type": "DiningTable"}],
        "strategy": "llm", "plan": [{"action": "Navigate", "object": "CoffeeTable"}]}


@pytest.fixture(scope="module")
def fake() -> Iterator[FakeOpenAI]:
    with FakeOpenAI() as f:
        yield f


@pytest.fixture(scope="module")
def llm_client(fake, service) -> Iterator[TestClient]:  # service: the model, loaded once
    settings = ReplanSettings(llm_base_url=fake.base_url, llm_model="fake-chat", llm_api_key="sk-test",
                              llm_timeout_s=0.5)
    c = ready_client(create_app(settings), timeout=30.0)
    yield c
    c.__exit__(None, None, None)


@pytest.fixture(autouse=True)
def reset(fake) -> None:
    fake.mode, fake.delay_s = "good", 0.0
    fake.requests.clear()


def test_llm_choice_is_used_and_the_plan_rewritten(llm_client, fake):
    r = llm_client.post("/replan", json=BODY)
    assert r.status_code == 200, r.text
    out = r.json()
    # the fake picks the first name sharing a word ("side table"), the embedding strategy would
    # not (a tie of one kind, broken by the closer name); it passes the role check (a flat surface)
    assert out["strategy"] == "llm" and out["replacement"] == "SideTable"
    assert out["plan"] == [{"action": "Navigate", "object": "SideTable"}]
    assert out["ranked"][0]["object_type"] == "DiningTable"  # embedding scores still reported
    sent = fake.requests[-1]
    assert sent["path"] == "/v1/chat/completions" and sent["auth"] == "Bearer sk-test"
    assert sent["body"]["model"] == "fake-chat" and sent["body"]["messages"][0]["role"] == "system"
    assert "Objects present: SideTable, DiningTable" in sent["body"]["messages"][-1]["content"]


def test_llm_choice_that_cannot_do_what_the_target_does_is_refused(llm_client, fake):
    """The fake names the DeskLamp for a Desk (they share a word); a Desk is a receptacle and a
    DeskLamp is not, so the choice does not stand, and the response says why."""
    body = {**BODY, "target": "Desk", "candidates": [{"object_type": "DeskLamp"}, {"object_type": "DiningTable"}],
            "plan": [{"action": "Navigate", "object": "Desk"}]}
    out = llm_client.post("/replan", json=body).json()
    assert out["replacement"] is None and out["plan"] == body["plan"] and len(fake.requests) == 1
    lamp = next(r for r in out["ranked"] if r["object_type"] == "DeskLamp")
    assert lamp["fails"] == ["another kind than Desk: flat surface", "receptacle, as Desk is"]


def test_default_strategy_makes_no_llm_call(llm_client, fake):
    out = llm_client.post("/replan", json={**BODY, "strategy": None}).json()
    assert out["strategy"] == "embedding" and out["replacement"] == "DiningTable" and fake.requests == []


def test_llm_null_is_an_abstention(llm_client, fake):
    out = llm_client.post("/replan", json={**BODY, "target": "Egg"}).json()
    assert out["replacement"] is None and out["plan"] == BODY["plan"] and len(fake.requests) == 1


@pytest.mark.parametrize(("mode", "status", "code"), [
    ("garbage", 502, "llm_bad_response"), ("stranger", 502, "llm_bad_response"),
    ("error", 502, "llm_bad_response"), ("off_protocol", 502, "llm_bad_response"),
    ("slow", 503, "llm_unavailable"),
])
def test_llm_failures_have_clear_codes(llm_client, fake, mode, status, code):
    fake.mode, fake.delay_s = mode, (1.0 if mode == "slow" else 0.0)
    r = llm_client.post("/replan", json=BODY)
    assert (r.status_code, r.json()["error"]["code"]) == (status, code), r.text
    fake.mode, fake.delay_s = "good", 0.0
    assert llm_client.post("/replan", json=BODY).status_code == 200


@pytest.mark.usefixtures("service")  # the model, loaded once
def test_llm_server_down_is_503():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]  # closed again before the request: nothing listens there
    c = ready_client(create_app(ReplanSettings(llm_base_url=f"http://127.0.0.1:{port}/v1")), timeout=30.0)
    try:
        r = c.post("/replan", json=BODY)
        assert (r.status_code, r.json()["error"]["code"]) == (503, "llm_unavailable")
        batch = c.post("/replan/batch", json={"items": [BODY, {**BODY, "strategy": "embedding"}]}).json()
        assert batch["results"][0]["error"]["code"] == "llm_unavailable"
        assert batch["results"][1]["result"]["replacement"] == "DiningTable"
    finally:
        c.__exit__(None, None, None)


@pytest.mark.usefixtures("service")
def test_strategy_llm_by_setting(fake):
    c = ready_client(create_app(ReplanSettings(llm_base_url=fake.base_url, strategy="llm")), timeout=30.0)
    try:
        out = c.post("/replan", json={**BODY, "strategy": None}).json()
        assert out["strategy"] == "llm" and len(fake.requests) == 1
    finally:
        c.__exit__(None, None, None)


@pytest.mark.parametrize(("content", "want"), [
    ('{"replacement": "DeskLamp"}', "DeskLamp"),
    ('Sure! {"replacement": "desk lamp"}', "DeskLamp"),
    ('{"replacement": null}', None),
    ('{"replacement": "none"}', None),
])
def test_parse_choice(content, want):
    assert parse_choice(content, ("DiningTable", "DeskLamp")) == want


@pytest.mark.parametrize("content", ["DeskLamp", '{"choice": "DeskLamp"}', '{"replacement": 3}',
                                     '{"replacement": "Sofa"}', '{"replacement": "DeskLamp"'])
def test_parse_choice_rejects(content):
    with pytest.raises(LLMBadResponse):
        parse_choice(content, ("DiningTable", "DeskLamp"))
