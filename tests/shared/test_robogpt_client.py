"""The Python client (robogpt_shared.clients.robogpt): against the orchestrator's app with a real
Redis (ASGI transport), and against scripted answers (httpx.MockTransport) for what a live app does
not do on demand: a dropped stream, a 503 on create, an episode that never ends."""

from __future__ import annotations

import asyncio
import json
import time
import uuid
from collections.abc import Callable

import httpx
import pytest
import redis

from robogpt_orchestrator.events import events_key
from robogpt_orchestrator.main import create_app
from robogpt_orchestrator.settings import OrchestratorSettings
from robogpt_shared.clients import AsyncRoboGPT, EpisodeEvent, EpisodeWaitTimeout, RoboGPT
from robogpt_shared.clients.robogpt.stream import _SSEParser
from robogpt_shared.contracts.episode import EpisodeNotFound, EpisodeStatus
from robogpt_shared.contracts.orchestrator import (
    CreateEpisodeResponse,
    EpisodeFinished,
    EpisodeOptions,
    EpisodeResponse,
    IdempotencyKeyReused,
    InvalidTask,
    ProceduralTask,
    TaskPathRefused,
    UnknownTask,
)
from robogpt_shared.contracts.planner import PlanResponse, UnknownBackend
from robogpt_shared.kit.errors import InvalidInput, Unauthorized, Unavailable

TRAJECTORY = "valid_seen/pick_and_place_simple-SoapBottle-None-Cabinet-414/trial_T20190908_110131_524518"
ORCH = "http://orch.test"
PLANNER = "http://planner.test"


@pytest.fixture(autouse=True)
def _no_tokens_from_the_environment(monkeypatch):
    monkeypatch.delenv("ORCHESTRATOR_API_TOKEN", raising=False)
    monkeypatch.delenv("ROBOGPT_INTERNAL_TOKEN", raising=False)


# --- against the orchestrator's app -----------------------------------------------------------


@pytest.fixture
def prefix() -> str:
    return f"c{uuid.uuid4().hex[:8]}"


def _app(redis_url: str, prefix: str, **settings):
    return create_app(OrchestratorSettings(
        redis_url=redis_url, redis_prefix=prefix, check_downstream=False,
        planner_url="http://127.0.0.1:1", perception_url="http://127.0.0.1:1", **settings))


@pytest.fixture
def app(redis_url, prefix):
    return _app(redis_url, prefix)


def _publish(redis_url: str, prefix: str, episode_id: str, kind: str, data: dict) -> str:
    return redis.Redis.from_url(redis_url).xadd(
        events_key(prefix, episode_id), {"kind": kind, "data": json.dumps(data)}).decode()


async def test_create_get_list_cancel_are_typed(app):
    async with AsyncRoboGPT(ORCH, transport=httpx.ASGITransport(app=app)) as robo:
        created = await robo.episodes.create("  Put a mug in the sink. ", trajectory=TRAJECTORY,
                                             step_instructions=["Walk to the sink."],
                                             options=EpisodeOptions(planner_backend="reference", seed=3))
        assert isinstance(created, CreateEpisodeResponse) and created.status is EpisodeStatus.QUEUED
        got = await robo.episodes.get(created.episode_id)
        assert isinstance(got, EpisodeResponse)
        assert got.instruction == "Put a mug in the sink." and got.step_instructions == ["Walk to the sink."]
        assert got.task.trajectory == TRAJECTORY and got.options.seed == 3
        assert got.options.planner_backend == "reference"
        listed = await robo.episodes.list(limit=10)
        assert created.episode_id in [e.episode_id for e in listed.episodes]
        cancelled = await robo.episodes.cancel(created.episode_id)
        assert cancelled.status is EpisodeStatus.CANCELLED
        with pytest.raises(EpisodeFinished):
            await robo.episodes.cancel(created.episode_id)
        with pytest.raises(EpisodeNotFound):
            await robo.episodes.get("nope")
        # options as a dict, and a procedural task, go through the same contract
        spec = {"kind": "hidden_in_container", "floor_plan": "FloorPlan1", "object_type": "Apple",
                "container_type": "Fridge"}
        generated = await robo.episodes.create("Find the apple.", procedural=spec, options={"max_steps": 5})
        got = await robo.episodes.get(generated.episode_id)
        assert got.task.kind == "procedural" and got.task.spec["object_type"] == "Apple"
        assert got.options.max_steps == 5
        again = await robo.episodes.create("Find the apple.", procedural=ProceduralTask(spec=spec))
        assert again.episode_id != generated.episode_id


async def test_error_envelopes_come_back_as_their_classes(app):
    async with AsyncRoboGPT(ORCH, transport=httpx.ASGITransport(app=app)) as robo:
        with pytest.raises(UnknownTask):
            await robo.episodes.create("a", trajectory="valid_seen/no_such_task/trial_0")
        with pytest.raises(TaskPathRefused) as refused:
            await robo.episodes.create("a", file="/etc/passwd")
        assert refused.value.code == "task_path_refused"
        with pytest.raises(InvalidTask):
            await robo.episodes.create("a", procedural={})
        await robo.episodes.create("a", trajectory=TRAJECTORY, idempotency_key="k-1")
        with pytest.raises(IdempotencyKeyReused):
            await robo.episodes.create("b", trajectory=TRAJECTORY, idempotency_key="k-1")
        with pytest.raises(InvalidInput):
            await robo.episodes.follow("x", after="not-an-id").__anext__()


def test_bad_values_are_refused_before_anything_is_sent():
    sent: list[httpx.Request] = []
    with RoboGPT(ORCH, planner_url=PLANNER, transport=httpx.MockTransport(sent.append)) as robo:
        with pytest.raises(InvalidInput) as bad:
            robo.episodes.create("   ", trajectory=TRAJECTORY)
        assert bad.value.detail[0]["loc"] == ["instruction"] or bad.value.detail[0]["loc"] == ("instruction",)
        with pytest.raises(InvalidInput):
            robo.episodes.create("a", trajectory=TRAJECTORY, options={"max_steps": 5000})
        with pytest.raises(InvalidInput):
            robo.plan("a", options={"temperature": 9})
        with pytest.raises(ValueError, match="exactly one"):
            robo.episodes.create("a", trajectory=TRAJECTORY, file="/x.json")
        with pytest.raises(ValueError, match="exactly one"):
            robo.episodes.create("a")
    assert sent == []


async def test_the_api_token_is_sent_and_needed(redis_url, prefix):
    app = _app(redis_url, prefix, api_token="s3cret")
    async with AsyncRoboGPT(ORCH, transport=httpx.ASGITransport(app=app)) as anonymous:
        with pytest.raises(Unauthorized):
            await anonymous.episodes.list()
    async with AsyncRoboGPT(ORCH, api_token="s3cret", transport=httpx.ASGITransport(app=app)) as robo:
        created = await robo.episodes.create("a", trajectory=TRAJECTORY)
        await robo.episodes.cancel(created.episode_id)
        events = [e async for e in robo.episodes.follow(created.episode_id)]
        assert [e.status for e in events] == [EpisodeStatus.CANCELLED]


def test_which_token_goes_where(monkeypatch):
    monkeypatch.setenv("ROBOGPT_INTERNAL_TOKEN", "stack-secret-0123456789")
    monkeypatch.setenv("ORCHESTRATOR_API_TOKEN", "from-env")
    seen: dict[str, httpx.Headers] = {}

    def handler(request: httpx.Request) -> httpx.Response:
        seen[request.url.host] = request.headers
        if request.url.host == "planner.test":
            return httpx.Response(200, json=PLAN)
        return httpx.Response(200, json={"episodes": [], "next_before": None})

    with RoboGPT(ORCH, planner_url=PLANNER, transport=httpx.MockTransport(handler)) as robo:
        robo.episodes.list()
        robo.plan("slice a tomato")
    assert seen["orch.test"]["authorization"] == "Bearer from-env"
    assert "x-internal-token" not in seen["orch.test"]  # the stack's secret never goes to the public API
    assert seen["planner.test"]["x-internal-token"] == "stack-secret-0123456789"
    assert "authorization" not in seen["planner.test"]
    with RoboGPT(ORCH, api_token="given", planner_url=PLANNER, internal_token="given-internal-token",
                 transport=httpx.MockTransport(handler)) as robo:
        robo.episodes.list()
        robo.plan("slice a tomato")
    assert seen["orch.test"]["authorization"] == "Bearer given"
    assert seen["planner.test"]["x-internal-token"] == "given-internal-token"


async def test_the_same_idempotency_key_gives_the_same_episode(app):
    async with AsyncRoboGPT(ORCH, transport=httpx.ASGITransport(app=app)) as robo:
        first = await robo.episodes.create("a", trajectory=TRAJECTORY, idempotency_key="same")
        again = await robo.episodes.create("a", trajectory=TRAJECTORY, idempotency_key="same")
        other = await robo.episodes.create("a", trajectory=TRAJECTORY)
    assert first.episode_id == again.episode_id != other.episode_id


def test_a_create_is_retried_under_one_idempotency_key():
    posts: list[httpx.Request] = []

    def handler(request: httpx.Request) -> httpx.Response:
        posts.append(request)
        if len(posts) == 1:
            raise httpx.ConnectError("connection refused")
        if len(posts) == 2:
            return httpx.Response(503, json={"error": {"code": "unavailable", "message": "redis", "detail": None}})
        return httpx.Response(202, json={"episode_id": "e1", "status": "queued"})

    with RoboGPT(ORCH, retries=2, transport=httpx.MockTransport(handler)) as robo:
        created = robo.episodes.create("a", trajectory=TRAJECTORY)
        assert created == CreateEpisodeResponse(episode_id="e1", status=EpisodeStatus.QUEUED)
        keys = [r.headers["idempotency-key"] for r in posts]
        assert len(keys) == 3 and len(set(keys)) == 1 and len(keys[0]) >= 16
        assert len({r.content for r in posts}) == 1  # the very same body each time
        robo.episodes.create("a", trajectory=TRAJECTORY)
        assert posts[-1].headers["idempotency-key"] != keys[0]  # a new call, a new key
        robo.episodes.create("a", trajectory=TRAJECTORY, idempotency_key="mine")
        assert posts[-1].headers["idempotency-key"] == "mine"


def test_a_create_that_keeps_failing_raises_the_typed_error():
    def handler(request: httpx.Request) -> httpx.Response:
        return httpx.Response(503, json={"error": {"code": "unavailable", "message": "redis down", "detail": None}})

    with RoboGPT(ORCH, retries=1, transport=httpx.MockTransport(handler)) as robo:
        with pytest.raises(Unavailable, match="redis down"):
            robo.episodes.create("a", trajectory=TRAJECTORY)


# --- the event stream -------------------------------------------------------------------------


def test_the_sse_parser_reads_the_standard():
    parser = _SSEParser()
    lines = [": stream of episode progress", "", "id: 1-0", "event: status", 'data: {"status":', 'data: "running"}',
             "", "retry: 2000", "ignored: x", "id:2-0", "event:step", 'data:{"index": 0}', "", "data: {}", "",
             "event: half", 'data: {"never": "dispatched"}']
    out = [item for line in lines if (item := parser.feed(line)) is not None]
    assert out == [("event", EpisodeEvent(id="1-0", type="status", data={"status": "running"})),
                   ("retry", 2000),
                   ("event", EpisodeEvent(id="2-0", type="step", data={"index": 0})),
                   ("event", EpisodeEvent(id="2-0", type="message", data={}))]
    assert out[0][1].status is EpisodeStatus.RUNNING and not out[0][1].finished
    assert EpisodeEvent(id="3-0", type="status", data={"status": "failed"}).finished
    assert EpisodeEvent(id="3-0", type="step", data={"status": "failed"}).status is None


async def test_follow_and_wait_against_the_app(app, redis_url, prefix):
    async with AsyncRoboGPT(ORCH, transport=httpx.ASGITransport(app=app)) as robo:
        eid = (await robo.episodes.create("a", trajectory=TRAJECTORY)).episode_id
        first = _publish(redis_url, prefix, eid, "status", {"status": "running", "attempt": 1})
        _publish(redis_url, prefix, eid, "step", {"index": 0, "action": "MoveAhead", "success": True})
        await robo.episodes.cancel(eid)  # publishes the final status event
        events = [e async for e in robo.episodes.follow(eid)]
        assert [(e.type, e.data.get("status")) for e in events] == [
            ("status", "running"), ("step", None), ("status", "cancelled")]
        assert events[0].id == first and events[-1].finished
        resumed = [e async for e in robo.episodes.follow(eid, after=first)]
        assert resumed == events[1:]
        done = await robo.episodes.wait(eid, timeout=10)
        assert done.status is EpisodeStatus.CANCELLED


def _sse(*events: tuple[str, str, dict] | str) -> bytes:
    out = [": stream of episode progress\n\n"]
    for e in events:
        out.append(e if isinstance(e, str) else f"id: {e[0]}\nevent: {e[1]}\ndata: {json.dumps(e[2])}\n\n")
    return "".join(out).encode()


def _episode(status: str) -> dict:
    return {
        "episode_id": "e1", "status": status, "instruction": "a", "step_instructions": [],
        "task": {"kind": "alfred", "trajectory": TRAJECTORY, "annotation": 0}, "options": {}, "plan": [],
        "step_index": 0, "current_subgoal": None, "steps_taken": 0, "failed_actions": 0, "replans": [],
        "metrics": None, "failure": None, "created_at": "2026-01-01T00:00:00Z", "updated_at": "2026-01-01T00:00:00Z",
    }


def _scripted(streams: list[Callable[[httpx.Request], httpx.Response]], status: Callable[[], str]):
    """A fake orchestrator: the n-th events request answers streams[n]; GET /episodes/e1 says status()."""
    seen: list[httpx.Request] = []

    def handler(request: httpx.Request) -> httpx.Response:
        if request.url.path.endswith("/events"):
            seen.append(request)
            return streams[min(len(seen), len(streams)) - 1](request)
        return httpx.Response(200, json=_episode(status()))

    return handler, seen


def test_follow_resumes_with_last_event_id_and_skips_transport_events():
    streams = [
        lambda r: httpx.Response(200, content=_sse(("1-0", "status", {"status": "running"}),
                                                   ("2-0", "plan", {"plan": ["Navigate Mug"]}))),  # ends early
        lambda r: httpx.Response(200, content=_sse(("3-0", "subgoal", {"index": 0}),
                                                   'retry: 10\nevent: unavailable\ndata: {"code": "unavailable"}\n\n')),
        lambda r: (_ for _ in ()).throw(httpx.ReadError("connection reset")),
        lambda r: httpx.Response(200, content=_sse(("4-0", "status", {"status": "succeeded"}),
                                                   ("5-0", "step", {"index": 99}))),  # nothing after the end
    ]
    handler, seen = _scripted(streams, lambda: "running")
    with RoboGPT(ORCH, transport=httpx.MockTransport(handler)) as robo:
        events = list(robo.episodes.follow("e1"))
    assert [e.id for e in events] == ["1-0", "2-0", "3-0", "4-0"]
    assert events[-1].status is EpisodeStatus.SUCCEEDED
    assert [r.headers.get("last-event-id") for r in seen] == [None, "2-0", "3-0", "3-0"]
    assert all(r.headers["accept"] == "text/event-stream" for r in seen)


def test_follow_ends_when_the_server_closes_the_stream_of_an_ended_episode():
    handler, seen = _scripted([lambda r: httpx.Response(200, content=_sse(": keep-alive\n\n"))], lambda: "failed")
    with RoboGPT(ORCH, transport=httpx.MockTransport(handler)) as robo:
        assert list(robo.episodes.follow("e1", after="7-0")) == []
    assert [r.headers.get("last-event-id") for r in seen] == ["7-0"]


def test_follow_gives_up_after_its_reconnects():
    def refuse(request: httpx.Request) -> httpx.Response:
        raise httpx.ConnectError("connection refused")

    handler, seen = _scripted([refuse], lambda: "running")
    with RoboGPT(ORCH, transport=httpx.MockTransport(handler)) as robo, pytest.raises(Unavailable):
        list(robo.episodes.follow("e1", reconnects=2))
    assert len(seen) == 3


def test_follow_does_not_retry_a_client_error():
    not_found = {"error": {"code": "episode_not_found", "message": "no episode nope", "detail": None}}
    handler, seen = _scripted([lambda r: httpx.Response(404, json=not_found)], lambda: "running")
    with RoboGPT(ORCH, transport=httpx.MockTransport(handler)) as robo, pytest.raises(EpisodeNotFound):
        list(robo.episodes.follow("nope"))
    assert len(seen) == 1


def test_leaving_a_sync_follow_early_closes_the_stream():
    handler, _ = _scripted([lambda r: httpx.Response(200, content=_sse(("1-0", "status", {"status": "running"}),
                                                                       ("2-0", "step", {"index": 0})))],
                           lambda: "running")
    with RoboGPT(ORCH, transport=httpx.MockTransport(handler)) as robo:
        for event in robo.episodes.follow("e1"):
            break
        assert event.id == "1-0"
        assert robo.episodes.get("e1").status is EpisodeStatus.RUNNING  # the client is still usable


# --- wait -------------------------------------------------------------------------------------


def test_wait_raises_a_timeout_error_when_the_episode_does_not_end():
    handler, _ = _scripted([lambda r: httpx.Response(200, content=_sse(("1-0", "status", {"status": "running"})))],
                           lambda: "running")
    with RoboGPT(ORCH, transport=httpx.MockTransport(handler)) as robo:
        t0 = time.monotonic()
        with pytest.raises(EpisodeWaitTimeout) as timed_out:
            robo.episodes.wait("e1", timeout=0.6, poll=0.05)
        assert time.monotonic() - t0 < 3
    assert isinstance(timed_out.value, TimeoutError)
    assert timed_out.value.episode_id == "e1" and timed_out.value.status is EpisodeStatus.RUNNING
    assert "still running after 0.6 s" in str(timed_out.value)


def test_wait_falls_back_to_polling_when_the_stream_cannot_be_had():
    polls = iter(["running", "running", "running", "succeeded"])
    handler, seen = _scripted([lambda r: httpx.Response(502, text="bad gateway")], lambda: next(polls, "succeeded"))
    with RoboGPT(ORCH, retries=0, transport=httpx.MockTransport(handler)) as robo:
        done = robo.episodes.wait("e1", timeout=20, poll=0.05)
    assert done.status is EpisodeStatus.SUCCEEDED
    assert len(seen) == 3  # the first try and its two reconnects, then polls


def test_wait_returns_at_once_for_an_ended_episode():
    handler, seen = _scripted([], lambda: "cancelled")
    with RoboGPT(ORCH, transport=httpx.MockTransport(handler)) as robo:
        assert robo.episodes.wait("e1", timeout=1).status is EpisodeStatus.CANCELLED
    assert seen == []


# --- plan, the sync client in a running loop, the local stack -----------------------------------

PLAN = {"subgoals": ["find a tomato"], "plan": [{"action": "Navigate", "object": "Tomato"}],
        "backend": "template", "model": "svm", "latency_ms": 1.5}


def test_plan_is_typed_and_its_errors_too():
    bodies: list[dict] = []

    def handler(request: httpx.Request) -> httpx.Response:
        body = json.loads(request.content)
        bodies.append(body)
        if body.get("backend") == "nope":
            return httpx.Response(422, json={"error": {"code": "unknown_backend", "message": "no backend nope",
                                                       "detail": None}})
        return httpx.Response(200, json=PLAN)

    with RoboGPT(planner_url=PLANNER, transport=httpx.MockTransport(handler)) as robo:
        plan = robo.plan("Slice a tomato.", steps=["Go to the counter."], backend="template")
        assert isinstance(plan, PlanResponse) and plan.plan[0].action == "Navigate"
        with pytest.raises(UnknownBackend):
            robo.plan("Slice a tomato.", backend="nope")
    assert bodies[0] == {"instruction": "Slice a tomato.", "steps": ["Go to the counter."], "backend": "template"}


async def test_the_sync_client_works_inside_a_running_loop():
    """As in a Jupyter cell: an event loop is running in this thread."""
    asyncio.get_running_loop()
    handler, _ = _scripted([lambda r: httpx.Response(200, content=_sse(("1-0", "status", {"status": "succeeded"})))],
                           lambda: "succeeded")
    robo = RoboGPT(ORCH, transport=httpx.MockTransport(handler))
    try:
        assert [e.type for e in robo.episodes.follow("e1")] == ["status"]
        assert robo.episodes.wait("e1", timeout=5).status is EpisodeStatus.SUCCEEDED
    finally:
        robo.close()
    with pytest.raises(RuntimeError, match="closed"):
        robo.episodes.get("e1")


def test_from_stack_reads_the_local_stacks_addresses_and_token(tmp_path, monkeypatch):
    (tmp_path / "stack.json").write_text(json.dumps({
        "redis_url": "redis://127.0.0.1:1/0", "redis_embedded": True, "started_at": 0.0,
        "internal_token": "the-stack-token-0123456789",
        "processes": [{"name": "redis", "pid": 1, "url": "redis://127.0.0.1:1/0", "log": ""},
                      {"name": "planner", "pid": 2, "url": "http://127.0.0.1:18001", "log": ""},
                      {"name": "orchestrator", "pid": 3, "url": "http://127.0.0.1:18000", "log": ""}]}))
    monkeypatch.setenv("ROBOGPT_HOME", str(tmp_path))
    with RoboGPT.from_stack() as robo:
        assert (robo.base_url, robo.planner_url) == ("http://127.0.0.1:18000", "http://127.0.0.1:18001")
        assert robo._async._planner._http.headers["x-internal-token"] == "the-stack-token-0123456789"
    with RoboGPT.from_stack(tmp_path, api_token="t") as robo:
        assert robo._async._orchestrator._http.headers["authorization"] == "Bearer t"
    state = json.loads((tmp_path / "stack.json").read_text())
    state["processes"][2]["env"] = {"ORCHESTRATOR_API_TOKEN": "the-api-token"}
    (tmp_path / "stack.json").write_text(json.dumps(state))
    with RoboGPT.from_stack(tmp_path) as robo:
        assert robo._async._orchestrator._http.headers["authorization"] == "Bearer the-api-token"
    with pytest.raises(FileNotFoundError, match="robogpt up"):
        AsyncRoboGPT.from_stack(tmp_path / "none")
