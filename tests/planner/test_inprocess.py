"""The in-process planner client: a PlannerPort like the HTTP client, the same plans as the service."""

from __future__ import annotations

import pytest
from robogpt_planner.inprocess import InProcessPlannerClient
from robogpt_planner.main import build_service
from robogpt_planner.service import PlannerService
from robogpt_planner.settings import PlannerSettings
from robogpt_shared.clients.planner import PlannerClient
from robogpt_shared.contracts.planner import (
    BackendsResponse,
    PlanBatchRequest,
    PlanRequest,
    UnknownBackend,
)
from robogpt_shared.kit.lifecycle import Lifecycle
from robogpt_shared.ports import PlannerPort

SOAP = "Put a clean bar of soap in the tub."
SETTINGS = PlannerSettings(backends=["template", "hf"], default_backend="template")


async def test_both_clients_are_planner_ports():
    client = InProcessPlannerClient(build_service(SETTINGS))
    assert isinstance(client, PlannerPort) and isinstance(client, Lifecycle)
    async with PlannerClient("http://127.0.0.1:1") as http:
        assert isinstance(http, PlannerPort)


async def test_plan_is_the_services_plan():
    service = build_service(SETTINGS)
    client = InProcessPlannerClient(service)
    assert not await client.ready()
    await client.warmup()
    assert await client.ready()
    request = PlanRequest(instruction=SOAP)
    got, want = await client.plan(request), await service.plan(request)
    assert got.plan == want.plan and got.subgoals == want.subgoals
    assert (got.backend, got.model) == (want.backend, want.model) == ("template", service.backends["template"].model)
    batch = await client.plan_batch(PlanBatchRequest(items=[request, PlanRequest(instruction=SOAP, backend="hf")]))
    assert batch.results[0].result.plan == want.plan
    assert batch.results[1].error.code == "backend_unavailable"
    with pytest.raises(UnknownBackend):
        await client.plan(PlanRequest(instruction=SOAP, backend="gpt9"))


async def test_backends_lists_every_backend_with_why_it_is_not_ready():
    async with InProcessPlannerClient(settings=SETTINGS) as client:
        await client.warmup()
        listed = await client.backends()
    assert isinstance(listed, BackendsResponse)
    info = {b.name: b for b in listed.backends}
    assert info["template"].ready and info["template"].default
    assert not info["hf"].ready and info["hf"].detail


async def test_warmup_calls_the_services_warmup_once(monkeypatch):
    service = build_service(SETTINGS)
    calls = []
    warm = PlannerService.warmup

    async def counted(self):
        calls.append(1)
        await warm(self)

    monkeypatch.setattr(PlannerService, "warmup", counted)
    client = InProcessPlannerClient(service)
    await client.warmup()
    await client.warmup()
    assert len(calls) == 1
    await InProcessPlannerClient(service).warmup()  # a service already warm is not warmed again
    assert len(calls) == 1


async def test_default_settings_build_the_default_backends():
    async with InProcessPlannerClient() as client:  # PlannerSettings(): not warmed, nothing loaded
        listed = await client.backends()
    assert [b.name for b in listed.backends] == PlannerSettings().backends
