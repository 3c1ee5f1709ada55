"""Chaos against the shared stack, bounded in time: a flood of simulator resets from outside and from
inside the stack while an episode runs, and NaN sent to perception. Nothing that runs is lost."""

from __future__ import annotations

import json
import time
from concurrent.futures import ThreadPoolExecutor

import httpx

from tests.integration.stack import Stack

TASK = {"kind": "alfred",
        "trajectory": "valid_seen/pick_and_place_simple-SoapBottle-None-Cabinet-414/trial_T20190908_110131_524518"}
RESET = {"trajectory_id": TASK["trajectory"], "render": False}


def _internal(stack: Stack) -> tuple[dict[str, str], str]:
    state = json.loads((stack.home / "stack.json").read_text())
    return state_urls(state), state["internal_token"]


def state_urls(state: dict) -> dict[str, str]:
    return {p["name"]: p["url"] for p in state["processes"] if p["url"].startswith("http")}


def test_a_flood_of_simulator_resets_kills_no_running_episode(stack: Stack):
    if stack.home is None:
        import pytest

        pytest.skip("needs the launcher's state (the internal token): ROBOGPT_BASE_URL stack")
    urls, token = _internal(stack)
    sim = urls["simulator"]
    body = {"instruction": "Put the soap bottle in the cabinet under the sink.", "task": TASK,
            "options": {"planner_backend": "reference"}}
    eid = httpx.post(f"{stack.orchestrator}/episodes", json=body, timeout=10).json()["episode_id"]
    deadline = time.monotonic() + 60
    while httpx.get(f"{stack.orchestrator}/episodes/{eid}", timeout=10).json()["steps_taken"] < 1:
        assert time.monotonic() < deadline, "the episode never started acting"
        time.sleep(0.1)  # it holds its simulator episode now

    with httpx.Client(timeout=30) as outsider:  # a local process without the stack's token
        refused = {outsider.post(f"{sim}/episodes", json=RESET).status_code for _ in range(200)}
    assert refused == {401}

    made: list[str] = []

    def insider_reset(_: int) -> int:
        r = httpx.post(f"{sim}/episodes", json=RESET, headers={"X-Internal-Token": token}, timeout=60)
        if r.status_code == 201:
            made.append(r.json()["episode_id"])
        else:
            assert r.json()["error"]["code"] == "at_capacity" and int(r.headers["Retry-After"]) >= 1
        return r.status_code

    try:
        with ThreadPoolExecutor(8) as pool:
            statuses = list(pool.map(insider_reset, range(80)))
        assert set(statuses) <= {201, 503} and statuses.count(503) >= 80 - 64  # never an eviction
        deadline = time.monotonic() + 120
        while (got := httpx.get(f"{stack.orchestrator}/episodes/{eid}", timeout=10).json())["status"] in (
                "queued", "running"):
            assert time.monotonic() < deadline, got
            time.sleep(0.5)
        assert got["status"] == "succeeded", got  # its simulator episode was never taken away
    finally:
        for episode in made:
            httpx.delete(f"{sim}/episodes/{episode}", headers={"X-Internal-Token": token}, timeout=10)


def test_nan_into_perception_is_refused_and_leaves_the_service_serving(stack: Stack):
    if stack.home is None:
        import pytest

        pytest.skip("needs the launcher's state (the internal token): ROBOGPT_BASE_URL stack")
    urls, token = _internal(stack)
    perception = urls["perception"]
    headers = {"X-Internal-Token": token, "content-type": "application/json"}
    r = httpx.post(f"{perception}/episodes/chaos-nan/map", content='{"targets": ["Apple"], "origin": [NaN, 1.0]}',
                   headers=headers, timeout=10)
    assert r.status_code == 422 and r.json()["error"]["code"] == "invalid_input"
    assert httpx.get(f"{perception}/episodes/chaos-nan/map", headers=headers, timeout=10).status_code == 404
    ok = httpx.post(f"{perception}/episodes/chaos-ok/map", json={"targets": ["Apple"], "origin": [0.0, 1.0]},
                    headers=headers, timeout=10)
    assert ok.status_code == 201
    assert httpx.get(f"{perception}/episodes/chaos-ok/map", headers=headers, timeout=10).status_code == 200
    httpx.delete(f"{perception}/episodes/chaos-ok/map", headers=headers, timeout=10)
