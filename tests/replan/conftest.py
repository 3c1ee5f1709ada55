"""Re-Plan fixtures: the real MiniLM model, loaded once per session and shared by every app."""

from __future__ import annotations

import asyncio
from collections.abc import Iterator
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from robogpt_replan.main import build_service, create_app
from robogpt_replan.service import ReplanService
from robogpt_replan.settings import ReplanSettings
from tests.support.ready import ready_client

DATA = Path(__file__).resolve().parents[2] / "data" / "replan"


@pytest.fixture(scope="session")
def service() -> ReplanService:
    """A warmed service (the model and the ontology embeddings loaded)."""
    svc = build_service(ReplanSettings())
    asyncio.run(svc.warmup())
    return svc


@pytest.fixture(scope="session")
def client(service: ReplanService) -> Iterator[TestClient]:
    """A ready app with default settings (the model is already loaded by `service`)."""
    c = ready_client(create_app(ReplanSettings()), timeout=30.0)
    yield c
    c.__exit__(None, None, None)
