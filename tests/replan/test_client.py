"""The typed client against a real uvicorn server on loopback: results and error classes."""

from __future__ import annotations

import asyncio
import socket
import threading
import time
from collections.abc import Iterator

import httpx
import pytest
import uvicorn

from robogpt_shared.clients.replan import ReplanClient
from robogpt_shared.contracts.plan import PlanStep
from robogpt_shared.contracts.replan import (
    Candidate,
    ReplanBatchRequest,
    ReplanRequest,
    UnknownCandidateType,
)
from robogpt_shared.kit.errors import Unavailable
from robogpt_replan.main import create_app
from robogpt_replan.settings import ReplanSettings


@pytest.fixture(scope="module")
def base_url(service) -> Iterator[str]:  # service: the model, loaded once
    sock = socket.socket()
    sock.bind(("127.0.0.1", 0))
    server = uvicorn.Server(uvicorn.Config(create_app(ReplanSettings()), log_level="warning"))
    thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, daemon=True)
    thread.start()
    url = f"http://127.0.0.1:{sock.getsockname()[1]}"
    for _ in range(400):
        try:
            if httpx.get(f"{url}/readyz").status_code == 200:
                break
        except httpx.HTTPError:
            pass
        time.sleep(0.05)
    yield url
    server.should_exit = True
    thread.join(10)
    sock.close()


async def _calls(url: str):
    async with ReplanClient(url) as client:
        one = await client.replan(ReplanRequest(
            target="Desk", candidates=[Candidate(object_type="DiningTable"), Candidate(object_type="Bed")],
            plan=[PlanStep.parse("Navigate Desk"), PlanStep.parse("Put Book")]))
        batch = await client.replan_batch(ReplanBatchRequest(items=[
            ReplanRequest(target="couch", candidates=[Candidate(object_type="Sofa")])]))
        try:
            await client.replan(ReplanRequest(target="couch", candidates=[Candidate(object_type="Warp drive")]))
        except UnknownCandidateType as exc:
            err = exc
        return one, batch, err


def test_client_round_trip_and_error_class(base_url):
    one, batch, err = asyncio.run(_calls(base_url))
    assert one.replacement == "DiningTable" and [s.text for s in one.plan] == ["Navigate DiningTable", "Put Book"]
    assert batch.results[0].result.replacement == "Sofa"
    assert err.code == "unknown_candidate_type" and err.status == 422 and err.detail == {"unknown": ["Warp drive"]}


def test_client_unreachable_is_unavailable():
    async def call() -> None:
        async with ReplanClient("http://127.0.0.1:9", retries=0) as client:
            await client.replan(ReplanRequest(target="couch", candidates=[]))

    with pytest.raises(Unavailable):
        asyncio.run(call())
