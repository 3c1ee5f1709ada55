"""The running stack end to end: health of every service through the orchestrator, the episodes
API against the real Redis, bad input, and (launcher only) status, restart persistence and a clean
shutdown."""

from __future__ import annotations

import json
import os
import uuid

import httpx
import pytest

from tests.integration.stack import Stack, run_cli, start

pytestmark = pytest.mark.integration
TASK = {"kind": "alfred", "trajectory": "valid_seen/pick_and_place_simple-SoapBottle-None-Cabinet-414/trial_T20190908_110131_524518"}
REAL_TASK = {"kind": "alfred",
             "trajectory": "valid_seen/pick_and_place_simple-SoapBottle-None-Cabinet-414/trial_T20190908_110131_524518"}


def test_orchestrator_is_ready_and_sees_every_service(stack: Stack):
    r = httpx.get(f"{stack.orchestrator}/readyz", timeout=10)
    assert r.status_code == 200, r.text
    checks = r.json()["checks"]
    assert {k: v for k, v in checks.items()} == {
        "redis": "ok", "planner": "ok", "perception": "ok", "replan": "ok", "simulator": "ok"
    }


def test_every_service_is_live_ready_and_exports_metrics(stack: Stack):
    if stack.home is None:
        pytest.skip("only the orchestrator is published by compose")
    for name, url in stack.urls.items():
        assert httpx.get(f"{url}/livez", timeout=5).json()["service"] == name
        assert httpx.get(f"{url}/readyz", timeout=5).status_code == 200, name
        assert "http_requests_total" in httpx.get(f"{url}/metrics", timeout=5).text
        assert httpx.get(f"{url}/openapi.json", timeout=5).json()["info"]["title"] == f"RoboGPT {name}"


def test_episode_roundtrip_with_idempotency_and_request_id(stack: Stack):
    key = uuid.uuid4().hex
    body = {"instruction": "Put the soap bottle in the cabinet under the sink.", "task": TASK}
    with httpx.Client(base_url=stack.orchestrator, timeout=10, headers=stack.headers) as http:
        first = http.post("/episodes", json=body, headers={"Idempotency-Key": key, "X-Request-ID": "it-1"})
        second = http.post("/episodes", json=body, headers={"Idempotency-Key": key})
        assert first.status_code == 202 and second.status_code == 200
        assert first.headers["X-Request-ID"] == "it-1"
        eid = first.json()["episode_id"]
        assert second.json()["episode_id"] == eid
        got = http.get(f"/episodes/{eid}").json()
        assert got["instruction"] == body["instruction"]
        assert eid in [e["episode_id"] for e in http.get("/episodes", params={"limit": 200}).json()["episodes"]]


@pytest.mark.parametrize(
    ("method", "path", "kwargs", "status", "code"),
    [
        ("POST", "/episodes", {"content": b"{oops", "headers": {"content-type": "application/json"}}, 400, "malformed_json"),
        ("POST", "/episodes", {"json": {"instruction": "x", "task": TASK, "surprise": 1}}, 422, "invalid_input"),
        ("POST", "/episodes", {"json": {"instruction": "x" * 20_000_000, "task": TASK}}, 413, "payload_too_large"),
        ("GET", "/episodes/nope", {}, 404, "episode_not_found"),
        ("GET", "/no/such/route", {}, 404, "not_found"),
        ("PUT", "/episodes", {}, 405, "method_not_allowed"),
    ],
)
def test_bad_input_gets_the_envelope(stack: Stack, method, path, kwargs, status, code):
    kwargs = {**kwargs, "headers": {**stack.headers, **kwargs.get("headers", {})}}
    r = httpx.request(method, f"{stack.orchestrator}{path}", timeout=30, **kwargs)
    assert r.status_code == status
    err = r.json()["error"]
    assert err["code"] == code and err["request_id"] == r.headers["X-Request-ID"]


def test_status_reports_each_service(stack: Stack):
    result = stack.run_cli("status", "--json")
    report = json.loads(result.stdout)
    assert result.returncode == 0 and report["all_ready"]
    assert set(report["services"]) == {"redis", "planner", "perception", "replan", "simulator", "orchestrator",
                                       "worker-0", "supervisor"}


def test_restart_keeps_episodes_and_down_leaves_no_process(tmp_path):
    """A second stack in its own state folder: episode survives down/up (embedded Redis with AOF)."""
    info = start(tmp_path)
    try:
        url = info["urls"]["orchestrator"]
        eid = httpx.post(f"{url}/episodes", json={"instruction": "keep me", "task": TASK}, timeout=10).json()["episode_id"]
        pids = [p["pid"] for p in json.loads((tmp_path / "stack.json").read_text())["processes"]]
    finally:
        down = run_cli(tmp_path, "down", timeout=60)
    assert down.returncode == 0
    for pid in pids:
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)
    assert run_cli(tmp_path, "status").returncode == 1
    info = start(tmp_path)
    try:
        got = httpx.get(f"{info['urls']['orchestrator']}/episodes/{eid}", timeout=10)
        assert got.status_code == 200 and got.json()["instruction"] == "keep me"
    finally:
        run_cli(tmp_path, "down", timeout=60)


def test_the_stacks_worker_runs_a_real_episode_to_the_end(stack: Stack):
    """A valid_seen task posted to the orchestrator: planned, acted out and scored by the stack's worker."""
    import time

    body = {"instruction": "Put the soap bottle in the cabinet under the sink.", "task": REAL_TASK}
    with httpx.Client(base_url=stack.orchestrator, timeout=30, headers=stack.headers) as http:
        eid = http.post("/episodes", json=body).json()["episode_id"]
        deadline = time.monotonic() + 300
        while (got := http.get(f"/episodes/{eid}").json())["status"] in ("queued", "running"):
            assert time.monotonic() < deadline, f"episode still {got['status']} after 300 s"
            time.sleep(1)
        events = http.get(f"/episodes/{eid}/events", timeout=30).text
    assert got["status"] == "succeeded", got["failure"]
    assert got["plan"][:2] == [{"action": "Navigate", "object": "SoapBottle"},
                               {"action": "Pickup", "object": "SoapBottle"}]
    m = got["metrics"]
    assert m["success"] and m["goal_conditions_met"] == m["goal_conditions_total"] > 0
    assert 0 < m["steps"] <= 1000 and m["expert_steps"] > 0
    assert "event: step" in events and '"succeeded"' in events
