"""The state of a local stack that `robogpt up` runs: `stack.json` in the state folder
(`ROBOGPT_HOME`, default `./.robogpt`): its processes (pid, URL, log, how to start each again), its
Redis, and the internal token (the file is 0600). The launcher (robogpt_cli.launcher) writes it;
the launcher, the supervisor and the Python client (`RoboGPT.from_stack`) read it through this.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

STATE_FILE = "stack.json"


def state_dir() -> Path:
    return Path(os.environ.get("ROBOGPT_HOME", ".robogpt")).resolve()


@dataclass
class ProcessInfo:
    """One process of the stack. `argv` and `env` (the variables it was given on top of the
    launcher's environment) say how to start it again; a process without `argv` joined the stack
    by itself (a `robogpt worker` started by hand) and is stopped by `down` but not restarted."""

    name: str
    pid: int
    url: str
    log: str
    argv: list[str] = field(default_factory=list)
    env: dict[str, str] = field(default_factory=dict)


@dataclass
class StackState:
    redis_url: str
    redis_embedded: bool
    processes: list[ProcessInfo] = field(default_factory=list)
    started_at: float = field(default_factory=time.time)
    internal_token: str = ""  # the services' shared secret (ROBOGPT_INTERNAL_TOKEN); the file is 0600

    def save(self, home: Path) -> None:
        path = home / STATE_FILE
        path.touch(mode=0o600, exist_ok=True)
        path.chmod(0o600)
        path.write_text(json.dumps(asdict(self), indent=2))

    @classmethod
    def load(cls, home: Path) -> StackState | None:
        path = home / STATE_FILE
        if not path.exists():
            return None
        raw = json.loads(path.read_text())
        return cls(
            redis_url=raw["redis_url"], redis_embedded=raw["redis_embedded"],
            processes=[ProcessInfo(**p) for p in raw["processes"]], started_at=raw["started_at"],
            internal_token=raw.get("internal_token", ""),
        )

    def urls(self) -> dict[str, str]:
        return {p.name: p.url for p in self.processes if p.url.startswith("http")}
