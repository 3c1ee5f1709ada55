"""Chaos on a private stack (`robogpt up --detach`), bounded in time: Redis killed, a worker killed,
a worker started by hand. Nothing is lost, the stack comes back without a person, and `robogpt down`
leaves no process behind."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest

from tests.integration.stack import run_cli, start

TASK = {"kind": "alfred",
        "trajectory": "valid_seen/pick_and_place_simple-SoapBottle-None-Cabinet-414/trial_T20190908_110131_524518"}


def _processes(home: Path) -> dict[str, dict]:
    return {p["name"]: p for p in json.loads((home / "stack.json").read_text())["processes"]}


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:
        done, _ = os.waitpid(pid, os.WNOHANG)
        return done == 0
    except ChildProcessError:
        return True


def _until(predicate, timeout: float, what: str):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.2)
    raise AssertionError(f"not within {timeout} s: {what}")


@pytest.fixture
def private_stack(tmp_path):
    if os.environ.get("ROBOGPT_BASE_URL"):
        pytest.skip("launcher-only test: the stack under test was started elsewhere (ROBOGPT_BASE_URL)")
    info = start(tmp_path)
    try:
        yield tmp_path, info
    finally:
        run_cli(tmp_path, "down", timeout=90)


def test_redis_and_worker_deaths_are_survived_and_down_stops_every_worker(private_stack):
    home, info = private_stack
    url = info["urls"]["orchestrator"]
    body = {"instruction": "Put the soap bottle in the cabinet under the sink.", "task": TASK,
            "options": {"planner_backend": "reference"}}
    eid = httpx.post(f"{url}/episodes", json=body, timeout=10).json()["episode_id"]
    time.sleep(1.5)  # the AOF is fsynced every second
    before = _processes(home)
    assert "supervisor" in before and _alive(before["supervisor"]["pid"])

    os.kill(before["redis"]["pid"], signal.SIGKILL)
    outage = httpx.get(f"{url}/episodes/{eid}", timeout=10)
    assert outage.status_code == 503 and outage.json()["error"]["code"] == "unavailable", outage.text
    assert outage.headers["Retry-After"]
    t0 = time.monotonic()
    back = _until(lambda: (r := httpx.get(f"{url}/episodes/{eid}", timeout=5)).status_code == 200 and r,
                  10, "the episode readable again after Redis died")
    assert back.json()["episode_id"] == eid and time.monotonic() - t0 <= 10
    assert _processes(home)["redis"]["url"] == before["redis"]["url"]  # the same port: clients just reconnect

    os.kill(before["worker-0"]["pid"], signal.SIGKILL)
    _until(lambda: _alive(_processes(home)["worker-0"]["pid"])
           and _processes(home)["worker-0"]["pid"] != before["worker-0"]["pid"], 15, "worker-0 restarted")
    final = _until(lambda: (r := httpx.get(f"{url}/episodes/{eid}", timeout=5).json())["status"]
                   in ("succeeded", "failed") and r, 120, "the episode finished (reclaimed if it was running)")
    assert final["status"] == "succeeded", final["failure"]

    env = {k: v for k, v in os.environ.items() if not k.startswith(("ORCHESTRATOR_", "REDIS_URL"))}
    hand = subprocess.Popen([sys.executable, "-m", "robogpt_cli.main", "worker", "--consumer", "by-hand"],
                            env={**env, "ROBOGPT_HOME": str(home)}, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    _until(lambda: "worker-by-hand" in _processes(home), 30, "the hand-started worker joined the stack")
    pids = [p["pid"] for p in _processes(home).values()]
    down = run_cli(home, "down", timeout=90)
    assert down.returncode == 0 and "worker-by-hand" in down.stderr + down.stdout
    assert hand.wait(timeout=15) is not None
    for pid in pids:
        assert not _alive(pid), pid
