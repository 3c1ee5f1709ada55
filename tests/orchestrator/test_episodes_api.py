"""The orchestrator's episodes API over TestClient with a real Redis."""

from __future__ import annotations

import uuid

import pytest
import redis
from fastapi.testclient import TestClient

from robogpt_orchestrator.main import create_app
from robogpt_orchestrator.queue import queue_key
from robogpt_orchestrator.settings import OrchestratorSettings

TASK = {"kind": "alfred", "trajectory": "valid_seen/pick_and_place_simple-SoapBottle-None-Cabinet-414/trial_T20190908_110131_524518"}


@pytest.fixture
def prefix() -> str:
    return f"t{uuid.uuid4().hex[:8]}"


@pytest.fixture
def client(redis_url, prefix):
    settings = OrchestratorSettings(redis_url=redis_url, redis_prefix=prefix, check_downstream=False,
                                    planner_url="http://127.0.0.1:1")  # no planner: backends are not checked
    with TestClient(create_app(settings)) as c:
        yield c


def test_create_enqueue_get_list_cancel(client, redis_url, prefix):
    r = client.post("/episodes", json={"instruction": "  Put a mug in the sink. ", "task": TASK})
    assert r.status_code == 202
    eid = r.json()["episode_id"]
    got = client.get(f"/episodes/{eid}").json()
    assert got["status"] == "queued" and got["instruction"] == "Put a mug in the sink."
    assert got["options"]["max_steps"] == 1000 and got["current_subgoal"] is None
    entries = redis.Redis.from_url(redis_url).xrange(queue_key(prefix))
    assert [e[1][b"episode_id"].decode() for e in entries] == [eid]
    listed = client.get("/episodes").json()
    assert [e["episode_id"] for e in listed["episodes"]] == [eid] and listed["next_before"] is None
    r = client.delete(f"/episodes/{eid}")
    assert r.status_code == 200 and r.json()["status"] == "cancelled"
    r = client.delete(f"/episodes/{eid}")
    assert (r.status_code, r.json()["error"]["code"]) == (409, "episode_finished")


def test_step_instructions_are_kept_with_the_episode(client):
    steps = ["Turn around and walk to the sink.", "Pick up the mug.", "Put the mug in the sink."]
    r = client.post("/episodes", json={"instruction": "Put a mug in the sink.", "step_instructions": steps,
                                       "task": TASK})
    got = client.get(f"/episodes/{r.json()['episode_id']}").json()
    assert got["step_instructions"] == steps


def test_idempotency_key_gives_one_episode(client, redis_url, prefix):
    body = {"instruction": "slice a tomato", "task": TASK}
    first = client.post("/episodes", json=body, headers={"Idempotency-Key": "k-1"})
    again = client.post("/episodes", json=body, headers={"Idempotency-Key": "k-1"})
    assert (first.status_code, again.status_code) == (202, 200)
    assert first.json()["episode_id"] == again.json()["episode_id"]
    other = client.post("/episodes", json={**body, "instruction": "other"}, headers={"Idempotency-Key": "k-1"})
    assert (other.status_code, other.json()["error"]["code"]) == (409, "idempotency_key_reused")
    assert redis.Redis.from_url(redis_url).xlen(queue_key(prefix)) == 1


@pytest.mark.parametrize(
    "body",
    [
        {"instruction": "   ", "task": TASK},
        {"instruction": "x" * 2001, "task": TASK},
        {"instruction": 3, "task": TASK},
        {"instruction": "a", "task": {"kind": "nope"}},
        {"instruction": "a", "task": TASK, "options": {"max_steps": 5000}},
        {"instruction": "a", "task": TASK, "extra": True},
        {"instruction": "a", "task": TASK, "step_instructions": ["go to the sink", "  "]},
        {"instruction": "a", "task": TASK, "step_instructions": ["x"] * 65},
    ],
)
def test_bad_input_is_4xx_and_writes_nothing(client, redis_url, prefix, body):
    r = client.post("/episodes", json=body)
    assert r.status_code == 422 and r.json()["error"]["code"] == "invalid_input"
    assert redis.Redis.from_url(redis_url).xlen(queue_key(prefix)) == 0


@pytest.mark.parametrize(
    ("task", "code"),
    [
        ({"kind": "alfred", "file": "../../../../etc/passwd"}, "task_path_refused"),
        ({"kind": "alfred", "file": "/proc/self/environ"}, "task_path_refused"),
        ({"kind": "alfred", "file": "alfred_traj/\x00valid_seen.jsonl.zst"}, "task_path_refused"),
        ({"kind": "alfred", "trajectory": "valid_seen/nope/none"}, "unknown_task"),
        ({"kind": "alfred"}, "invalid_task"),
        ({"kind": "procedural", "spec": {}}, "invalid_task"),
        ({"kind": "procedural", "spec": {"scene": "FloorPlan1", "goal": {"nonsense": 1}}}, "invalid_task"),
    ],
)
def test_a_task_that_cannot_run_is_refused_at_the_door(client, redis_url, prefix, task, code):
    from robogpt_orchestrator.settings import REPO_DATA

    r = client.post("/episodes", json={"instruction": "do it", "task": task})
    assert (r.status_code, r.json()["error"]["code"]) == (422, code), r.text
    assert str(REPO_DATA) not in r.text and "/work" not in r.text  # no server folder in any detail
    assert redis.Redis.from_url(redis_url).xlen(queue_key(prefix)) == 0
    assert client.get("/episodes").json()["episodes"] == []


def test_a_task_file_inside_the_data_folders_is_read_at_the_door(redis_url, prefix, tmp_path):
    import json

    from robogpt_shared.alfred import find_trajectory

    (tmp_path / "task.json").write_text(json.dumps(find_trajectory(TASK["trajectory"])))
    (tmp_path / "broken.json").write_text("{not json")
    (tmp_path / "list.json").write_text("[]")
    settings = OrchestratorSettings(redis_url=redis_url, redis_prefix=prefix, check_downstream=False,
                                    planner_url="http://127.0.0.1:1", data_dirs=[tmp_path])
    with TestClient(create_app(settings)) as client:
        def post(name: str):
            return client.post("/episodes", json={"instruction": "do it",
                                                  "task": {"kind": "alfred", "file": str(tmp_path / name)}})

        assert post("task.json").status_code == 202
        for name, code in (("missing.json", "unknown_task"), ("broken.json", "invalid_task"),
                           ("list.json", "invalid_task")):
            r = post(name)
            assert (r.status_code, r.json()["error"]["code"]) == (422, code), name
        assert len(client.get("/episodes").json()["episodes"]) == 1


async def test_an_unknown_planner_backend_is_refused_and_an_unreachable_planner_lets_it_in(redis_url, prefix):
    import redis.asyncio as aioredis

    from robogpt_shared.contracts.orchestrator import (
        AlfredTask,
        CreateEpisodeRequest,
        EpisodeOptions,
        UnknownPlannerBackend,
    )
    from robogpt_shared.store import EpisodeStore

    from robogpt_orchestrator.service import EpisodeService

    r = aioredis.Redis.from_url(redis_url)
    store = EpisodeStore(r, prefix=prefix, ttl_s=60)
    known: dict[str, set[str] | None] = {"now": {"robo", "template"}}

    async def backends():
        return known["now"]

    service = EpisodeService(store, r, idempotency_ttl_s=60, planner_backends=backends)

    def request(backend: str) -> CreateEpisodeRequest:
        return CreateEpisodeRequest(instruction="go", task=AlfredTask(**TASK),
                                    options=EpisodeOptions(planner_backend=backend))

    with pytest.raises(UnknownPlannerBackend) as refused:
        await service.create(request("gpt9"), None)
    assert "reference" in refused.value.detail["known"]
    for ok in ("robo", "template", "reference"):
        assert (await service.create(request(ok), None))[1]
    known["now"] = None  # the planner cannot be asked: the worker will say
    assert (await service.create(request("gpt9"), None))[1]
    await r.aclose()


async def test_a_perception_backend_the_service_does_not_serve_is_refused_at_the_door_and_in_the_worker(
        redis_url):
    import redis.asyncio as aioredis

    from robogpt_shared.contracts.backends import BackendListResponse
    from robogpt_shared.contracts.orchestrator import (
        AlfredTask,
        CreateEpisodeRequest,
        EpisodeOptions,
        PerceptionBackendUnavailable,
    )
    from robogpt_shared.store import EpisodeStore

    from robogpt_orchestrator.service import EpisodeService
    from robogpt_orchestrator.workerd import build_runner

    r = aioredis.Redis.from_url(redis_url)
    served: dict[str, str | None] = {"now": "gt"}

    async def perception_backend():
        return served["now"]

    service = EpisodeService(EpisodeStore(r, prefix=f"pb{uuid.uuid4().hex[:6]}", ttl_s=60), r, idempotency_ttl_s=60,
                             perception_backend=perception_backend)

    def request(backend: str) -> CreateEpisodeRequest:
        return CreateEpisodeRequest(instruction="go", task=AlfredTask(**TASK),
                                    options=EpisodeOptions(perception_backend=backend))

    with pytest.raises(PerceptionBackendUnavailable) as refused:
        await service.create(request("learned"), None)
    assert refused.value.status == 422 and refused.value.detail["served"] == "gt"
    assert (await service.create(request("gt"), None))[1]
    served["now"] = None  # perception cannot say: taken, the worker checks
    assert (await service.create(request("learned"), None))[1]
    await r.aclose()

    class Perception:
        async def backends(self):
            return BackendListResponse(backends=[], active="gt")

    runner, downstream = build_runner(OrchestratorSettings())
    downstream.perception = Perception()
    assert await runner.downstream_for("gt") is downstream
    with pytest.raises(PerceptionBackendUnavailable):
        await runner.downstream_for("learned")
    await downstream.aclose()


def test_unknown_episode_and_paging(client):
    r = client.get("/episodes/does-not-exist")
    assert (r.status_code, r.json()["error"]["code"]) == (404, "episode_not_found")
    assert client.get("/episodes/bad%20id").status_code == 422
    ids = [client.post("/episodes", json={"instruction": f"i{i}", "task": TASK}).json()["episode_id"]
           for i in range(5)]
    p1 = client.get("/episodes", params={"limit": 3}).json()
    p2 = client.get("/episodes", params={"limit": 3, "before": p1["next_before"]}).json()
    seen = [e["episode_id"] for e in p1["episodes"] + p2["episodes"]]
    assert sorted(seen) == sorted(ids) and p2["next_before"] is None


def test_readyz_checks_redis(redis_url, prefix):
    settings = OrchestratorSettings(redis_url="redis://127.0.0.1:1/0", redis_prefix=prefix, check_downstream=False)
    with TestClient(create_app(settings)) as c:
        r = c.get("/readyz")
        assert r.status_code == 503 and r.json()["checks"]["redis"] != "ok"
    settings = OrchestratorSettings(redis_url=redis_url, redis_prefix=prefix, check_downstream=True,
                                    planner_url="http://127.0.0.1:1")
    with TestClient(create_app(settings)) as c:
        checks = c.get("/readyz").json()["checks"]
        assert checks["redis"] == "ok" and checks["planner"].startswith("unreachable")


async def test_typed_client_roundtrip_and_error_mapping(redis_url, prefix):
    import httpx

    from robogpt_shared.clients.orchestrator import OrchestratorClient
    from robogpt_shared.contracts.orchestrator import AlfredTask, CreateEpisodeRequest, EpisodeFinished
    from robogpt_shared.store import EpisodeNotFound

    app = create_app(OrchestratorSettings(redis_url=redis_url, redis_prefix=prefix, check_downstream=False))
    async with app.router.lifespan_context(app):
        client = OrchestratorClient("http://orch", transport=httpx.ASGITransport(app=app))
        req = CreateEpisodeRequest(instruction="put a mug away", task=AlfredTask(**TASK))
        made = await client.create_episode(req, idempotency_key="k")
        again = await client.create_episode(req, idempotency_key="k")
        assert made.episode_id == again.episode_id
        assert (await client.get_episode(made.episode_id)).instruction == "put a mug away"
        assert [e.episode_id for e in (await client.list_episodes()).episodes] == [made.episode_id]
        await client.cancel_episode(made.episode_id)
        with pytest.raises(EpisodeFinished):
            await client.cancel_episode(made.episode_id)
        with pytest.raises(EpisodeNotFound):
            await client.get_episode("missing")
        await client.aclose()


def test_a_last_event_id_that_is_no_stream_id_is_a_422_before_the_stream(client):
    eid = client.post("/episodes", json={"instruction": "go", "task": TASK}).json()["episode_id"]
    for bad in ("99999999999999999999-0", "1-18446744073709551616", "1-2-3", "x"):
        r = client.get(f"/episodes/{eid}/events", headers={"Last-Event-ID": bad})
        assert r.status_code == 422 and r.json()["error"]["code"] == "invalid_input", (bad, r.text)
