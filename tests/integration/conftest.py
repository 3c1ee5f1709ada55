"""The integration tier: real processes and a real Redis.

By default it runs `robogpt up --detach --base-port 0` (embedded Redis on a free port, the five
services on free ports) in a private state folder and `robogpt down` at the end. With
`ROBOGPT_BASE_URL=http://host:8000` it tests an already running stack instead (e.g. `docker compose
up`): then only the orchestrator's URL is used (with `ORCHESTRATOR_API_TOKEN`, if set, as its API
token), and launcher-only tests skip, saying why.
"""

from __future__ import annotations

import os
from collections.abc import Iterator

import pytest

from tests.integration.stack import Stack, run_cli, start


@pytest.fixture(scope="session")
def stack(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Stack]:
    base = os.environ.get("ROBOGPT_BASE_URL")
    if base:
        token = os.environ.get("ORCHESTRATOR_API_TOKEN")
        yield Stack(orchestrator=base.rstrip("/"), urls={"orchestrator": base.rstrip("/")}, home=None,
                    headers={"Authorization": f"Bearer {token}"} if token else {})
        return
    home = tmp_path_factory.mktemp("stack")
    info = start(home)
    try:
        yield Stack(orchestrator=info["urls"]["orchestrator"], urls=info["urls"], home=home)
    finally:
        run_cli(home, "down", timeout=60)
