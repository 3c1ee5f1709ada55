"""A TestClient whose app has finished its start-up: `/readyz` answers 200."""

from __future__ import annotations

import time

from fastapi import FastAPI
from fastapi.testclient import TestClient


def ready_client(app: FastAPI, timeout: float = 20.0) -> TestClient:
    """Enter the app's lifespan and wait for readiness; the caller exits the client."""
    client = TestClient(app)
    client.__enter__()
    deadline = time.monotonic() + timeout
    while client.get("/readyz").status_code != 200:
        if time.monotonic() > deadline:
            raise AssertionError(client.get("/readyz").json())
        time.sleep(0.05)
    return client
