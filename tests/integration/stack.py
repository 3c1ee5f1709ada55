"""Helpers of the integration tier: run the `robogpt` CLI against a private state folder."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import pytest

ROBOGPT = [sys.executable, "-m", "robogpt_cli.main"]


@dataclass
class Stack:
    orchestrator: str
    urls: dict[str, str]
    home: Path | None  # None: a stack we did not start
    headers: dict[str, str] = field(default_factory=dict)  # the public API's token, when it has one

    def run_cli(self, *args: str, timeout: float = 120) -> subprocess.CompletedProcess:
        if self.home is None:
            pytest.skip("launcher-only test: the stack under test was started elsewhere (ROBOGPT_BASE_URL)")
        return run_cli(self.home, *args, timeout=timeout)


def run_cli(home: Path, *args: str, timeout: float = 120, env: dict | None = None) -> subprocess.CompletedProcess:
    full_env = {**os.environ, "ROBOGPT_HOME": str(home)}
    # a stack of its own: the embedded Redis and its own tokens, not those of a stack under test
    # (scripts/compose-test exports ORCHESTRATOR_API_TOKEN and ROBOGPT_INTERNAL_TOKEN), unless a test passes them
    for key in ("REDIS_URL", "ORCHESTRATOR_API_TOKEN", "ROBOGPT_INTERNAL_TOKEN"):
        full_env.pop(key, None)
    full_env.update(env or {})
    return subprocess.run([*ROBOGPT, *args], capture_output=True, text=True, timeout=timeout, env=full_env)


def start(home: Path) -> dict:
    result = run_cli(home, "up", "--detach", "--base-port", "0", "--timeout", "120", timeout=180)
    assert result.returncode == 0, f"robogpt up failed:\n{result.stdout}\n{result.stderr[-3000:]}"
    return json.loads(result.stdout.strip().splitlines()[-1])
