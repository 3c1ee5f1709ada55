"""The typed client against the real app (ASGI transport): models back, errors as their classes."""

import httpx
import pytest
from robogpt_shared.clients.planner import PlannerClient
from robogpt_shared.contracts.planner import (
    BackendUnavailable,
    PlanBatchRequest,
    PlanRequest,
    UnknownBackend,
)
from robogpt_shared.kit.errors import InvalidInput


@pytest.fixture
def planner(client):
    return PlannerClient("http://planner", transport=httpx.ASGITransport(app=client.app), retries=0)


async def test_plan_and_batch(planner):
    response = await planner.plan(PlanRequest(instruction="Put a clean bar of soap in the tub."))
    assert response.backend == "template" and response.plan[0].text == "Navigate SoapBar"
    batch = await planner.plan_batch(PlanBatchRequest(items=[PlanRequest(instruction="Put two books on the desk.")]))
    assert [s.text for s in batch.results[0].result.plan].count("Put Book") == 2
    names = {b.name for b in (await planner.backends()).backends}
    assert "template" in names


async def test_errors_map_back_to_their_classes(planner):
    with pytest.raises(UnknownBackend):
        await planner.plan(PlanRequest(instruction="Put the soap in the tub.", backend="gpt9"))
    with pytest.raises(BackendUnavailable):  # registered but PLANNER_OPENAI_BASE_URL is unset
        await planner.plan(PlanRequest(instruction="Put the soap in the tub.", backend="openai"))
    with pytest.raises(InvalidInput):
        await planner.request("POST", "/plan", json={"instruction": "  "})
