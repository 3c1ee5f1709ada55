"""Re-Plan fixtures: the real MiniLM model, loaded once per session and shared by every app."""

from __future__ import annotations

import asyncio
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from robogpt_replan.main import build_service, create_app
from robogpt_replan.service import ReplanService
from robogpt_replan.settings import ReplanSettings

DATA = Path(__file__).resolve().parents[2] / "data" / "replan"


@pytest.fixture(scope="session")
def service() -> ReplanService:
    """A warmed service (the model and the ontology embeddings loaded)."""
    svc = build_service(ReplanSettings())
    asyncio.run(svc.warmup())
    return svc


def ready_client(app) -> TestClient:
    client = TestClient(app)
    client.__enter__()
    for _ in range(600):
        if client.get("/readyz").status_code == 200:
            return client
        time.sleep(0.05)
    raise AssertionError(client.get("/readyz").json())


@pytest.fixture(scope="session")
def client(service: ReplanService) -> Iterator[TestClient]:
    """A ready app with default settings (the model is already loaded by `service`)."""
    c = ready_client(create_app(ReplanSettings()))
    yield c
    c.__exit__(None, None, None)
