"""The viewer's pages and JSON over TestClient with a real Redis; frames replayed on the in-process simulator."""

from __future__ import annotations

import asyncio
import base64
import json
import re
import uuid
from pathlib import Path

import pytest
import redis.asyncio as aioredis
from fastapi.testclient import TestClient

from robogpt_shared.contracts.episode import EpisodeState, EpisodeStatus, ReplanRecord
from robogpt_shared.store import EpisodeStore
from robogpt_orchestrator.main import create_app
from robogpt_orchestrator.settings import OrchestratorSettings
from tests.viewer.conftest import TASK, write_evaluation


@pytest.fixture
def prefix() -> str:
    return f"v{uuid.uuid4().hex[:8]}"


@pytest.fixture
def eval_root(tmp_path: Path, live_run) -> Path:
    root = tmp_path / "evals"
    write_evaluation(root / "run1", live_run)
    outside = tmp_path / "not-configured"
    outside.mkdir()
    (outside / "results.jsonl").write_text((root / "run1" / "results.jsonl").read_text())
    return root


@pytest.fixture
def client(redis_url, prefix, eval_root):
    from robogpt_simulator.inprocess import InProcessSimulatorClient

    settings = OrchestratorSettings(redis_url=redis_url, redis_prefix=prefix, check_downstream=False,
                                    eval_dirs=[eval_root])
    with TestClient(create_app(settings, replay_simulator=InProcessSimulatorClient())) as c:
        yield c


def _store_episode(redis_url: str, prefix: str, records, status=EpisodeStatus.RUNNING) -> str:
    async def go() -> str:
        redis = aioredis.Redis.from_url(redis_url)
        store = EpisodeStore(redis, prefix=prefix)
        state = EpisodeState(episode_id=uuid.uuid4().hex, instruction="Put the soap bottle in the cabinet.",
                             task=TASK, options={"seed": 0, "planner_backend": "template"}, status=status,
                             replans=[ReplanRecord(step_index=0, target="Table", replacement="Desk", similarity=0.83)])
        await store.create(state)
        for r in records:
            await store.append_step(state.episode_id, r)
        await redis.aclose()
        return state.episode_id

    return asyncio.run(go())


def test_index_lists_episodes_and_every_form_control_has_a_label(client):
    eid = client.post("/episodes", json={"instruction": "Put the soap bottle away.", "task": TASK}).json()["episode_id"]
    page = client.get("/")
    assert page.status_code == 200 and page.headers["content-type"].startswith("text/html")
    html = page.text
    assert f'href="/episodes/{eid}/view"' in html and "Put the soap bottle away." in html
    controls = re.findall(r'<(?:input|select|textarea)[^>]*\bid="([^"]+)"', html)
    assert {"task", "instruction", "steps", "planner", "perception", "replan"} <= set(controls)
    for cid in controls:
        assert f'<label for="{cid}"' in html, f"no label for #{cid}"
    assert f'value="trajectory:{TASK["trajectory"]}"' in html  # the picker offers the shipped tasks
    option = re.search(rf'<option value="trajectory:{re.escape(TASK["trajectory"])}"[^>]*>', html)[0]
    steps = re.search(r'data-steps="([^"]*)"', option)[1].split("\n")  # the annotation's own, for the form
    assert len(steps) >= 2 and all(s.strip() for s in steps)
    assert '<html lang="en">' in html and "/evaluations/run1/view" in html


def test_unknown_or_malformed_episode_id_gives_a_not_found_page(client):
    for eid in ("0123456789abcdef", "no%20such", "x" * 200):
        r = client.get(f"/episodes/{eid}/view")
        assert r.status_code == 404 and r.headers["content-type"].startswith("text/html")
        assert "Not found" in r.text and 'role="alert"' in r.text
    r = client.get("/episodes/0123456789abcdef/replay")
    assert (r.status_code, r.json()["error"]["code"]) == (404, "episode_not_found")
    r = client.get("/episodes/0123456789abcdef/frames/0/rgb.png")
    assert (r.status_code, r.json()["error"]["code"]) == (404, "episode_not_found")


def test_an_episode_without_frames_shows_a_waiting_state(client):
    eid = client.post("/episodes", json={"instruction": "Put the soap bottle away.", "task": TASK}).json()["episode_id"]
    page = client.get(f"/episodes/{eid}/view")
    assert page.status_code == 200
    assert 'id="waiting"' in page.text and "Waiting for the first frame" in page.text
    assert re.search(r'<div id="views"[^>]*\bhidden', page.text)  # no image is shown before there is one
    assert f'data-events="/episodes/{eid}/events"' in page.text
    replay = client.get(f"/episodes/{eid}/replay").json()
    assert replay["steps"] == [] and replay["episode"]["live"] is True and replay["episode"]["status"] == "queued"
    for url in (f"/episodes/{eid}/frames/0", f"/episodes/{eid}/frames/0/rgb.png"):
        r = client.get(url)
        assert (r.status_code, r.json()["error"]["code"]) == (409, "frame_not_ready")


def test_frames_of_a_recorded_episode_are_the_live_frames(client, redis_url, prefix, live_run):
    eid = _store_episode(redis_url, prefix, live_run.records)
    replay = client.get(f"/episodes/{eid}/replay").json()
    n = len(live_run.records)
    assert len(replay["steps"]) == n and replay["steps"][3]["pose"] is not None
    assert replay["episode"]["replans"][0] == {"step_index": 0, "target": "Table", "replacement": "Desk",
                                               "similarity": 0.83}
    for k in (n, 4, 0):
        info = client.get(f"/episodes/{eid}/frames/{k}").json()
        assert info["step"] == k and info["steps_available"] == n and info["diverged_at"] is None
        assert info["action"] == (None if k == 0 else json.loads(live_run.records[k - 1].model_dump_json()))
        assert info["known"] and info["images"]["rgb"] == f"/episodes/{eid}/frames/{k}/rgb.png"
        png = client.get(info["images"]["rgb"])
        assert png.headers["content-type"] == "image/png"
        assert png.content == base64.b64decode(live_run.observations[k].frames.rgb)
        for view in ("depth", "segmentation"):
            r = client.get(info["images"][view])
            assert r.status_code == 200 and r.content.startswith(b"\x89PNG")
    assert client.get(f"/episodes/{eid}/frames/{n + 1}").json()["error"]["code"] == "frame_not_ready"
    assert client.get(f"/episodes/{eid}/frames/2/thermal.png").status_code == 422
    assert client.get(f"/episodes/{eid}/frames/-1").status_code == 422


def test_evaluations_list_only_configured_folders_and_link_failed_episodes_to_replays(client, live_run):
    listed = client.get("/evaluations").json()["evaluations"]
    assert [e["name"] for e in listed] == ["run1"]  # not-configured/ is outside eval_dirs
    assert listed[0]["episodes"] == 3 and listed[0]["ablations"] == ["full", "no-replan"]
    detail = client.get("/evaluations/run1").json()
    assert [r["replayable"] for r in detail["rows"]] == [True, True, False]
    assert detail["chart"] == "/evaluations/run1/table.png" and detail["table"]["no-replan"]["replans"] == 1
    assert client.get("/evaluations/run1/table.png").content.startswith(b"\x89PNG")
    page = client.get("/evaluations/run1/view").text
    assert "/evaluations/run1/episodes/1/view" in page and "target_not_found" in page
    assert "/evaluations/run1/episodes/2/view" not in page  # the old line has no replay data
    view = client.get("/evaluations/run1/episodes/1/view")
    assert view.status_code == 200 and 'data-replay="/evaluations/run1/episodes/1/replay"' in view.text
    assert "data-events" not in view.text
    replay = client.get("/evaluations/run1/episodes/1/replay").json()
    assert replay["episode"]["live"] is False and len(replay["steps"]) == 6
    assert replay["episode"]["replans"][0]["replacement"] == "Desk"
    png = client.get("/evaluations/run1/episodes/1/frames/5/rgb.png")
    assert png.content == base64.b64decode(live_run.observations[5].frames.rgb)
    assert client.get("/evaluations/run1/episodes/1/frames/7").json()["error"]["code"] == "frame_not_ready"


@pytest.mark.parametrize("url", ["/evaluations/not-configured", "/evaluations/..%2Fnot-configured", "/evaluations/%2E%2E", "/evaluations/run1/episodes/2/replay",
                                 "/evaluations/run1/episodes/99/replay", "/evaluations/nope/table.png"])
def test_evaluation_lookups_outside_what_is_configured_are_not_found(client, url):
    r = client.get(url)
    assert r.status_code in (404, 422) and r.json()["error"]["code"] in ("evaluation_not_found", "invalid_input", "not_found")


def test_evaluation_pages_for_unknown_names_are_not_found_pages(client):
    for url in ("/evaluations/nope/view", "/evaluations/run1/episodes/2/view", "/evaluations/run1/episodes/x/view"):
        r = client.get(url)
        assert r.status_code == 404 and "Not found" in r.text


def test_static_files(client):
    for name, kind in [("viewer.css", "text/css"), ("viewer.js", "text/javascript"), ("index.js", "text/javascript")]:
        r = client.get(f"/static/{name}")
        assert r.status_code == 200 and r.headers["content-type"].startswith(kind) and len(r.content) > 200
    r = client.get("/static/..%2Fmain.py")
    assert r.status_code == 404 and r.json()["error"]["code"] in ("unknown_static_file", "not_found")


BAD_LINES = [
    b"{not json",
    b"[1, 2]",
    b'{"key": "m", "ablation": "full", "metrics": {"success": "maybe", "steps": -3}}',
    b'{"key": "r", "ablation": "full", "replans": "many", "status": 7}',
    b'{"key": "s", "ablation": "full", "steps": [[1, 2]], "task": {"kind": "alfred", "file": 3}}',
    b'{"key": ["k"], "ablation": {"a": 1}, "failure": {"code": 1}, "options": "x", "steps": "abc"}',
    b"\xff\xfe not utf-8 \xff",
    b'{"key": "n", "ablation": "full", "metrics": {"success": true, "goal_conditions_met": 1, '
    b'"goal_conditions_total": 1, "steps": NaN, "expert_steps": 5}}',
]


def test_malformed_lines_of_results_jsonl_never_break_the_evaluation_pages(client, eval_root):
    results = eval_root / "run1" / "results.jsonl"
    results.write_bytes(results.read_bytes() + b"\n".join(BAD_LINES) + b"\n")
    for url in ("/evaluations", "/evaluations/run1", "/evaluations/run1/view", "/"):
        r = client.get(url)
        assert r.status_code == 200, (url, r.text[:300])
    detail = client.get("/evaluations/run1").json()
    assert [r["index"] for r in detail["rows"]][:3] == [0, 1, 2]  # the good rows are all there
    for index in range(3, 3 + len(BAD_LINES)):
        for tail in ("view", "replay", "frames/0", "frames/0/rgb.png"):
            r = client.get(f"/evaluations/run1/episodes/{index}/{tail}")
            assert r.status_code < 500, (index, tail, r.status_code, r.text[:300])
