"""Re-Plan's strategy registry, `GET /backends`, and the in-process client next to the typed HTTP
client: both are ReplanPorts and answer alike."""

from __future__ import annotations

import asyncio
import copy

import httpx
import pytest
from fastapi.testclient import TestClient

from robogpt_shared.clients.replan import ReplanClient
from robogpt_shared.contracts.backends import BackendListResponse
from robogpt_shared.contracts.replan import Candidate, ReplanRequest, ReplanStrategy
from robogpt_shared.kit.registry import Registry, UnknownBackendName
from robogpt_shared.ports import ReplanPort
from robogpt_replan import service as service_module
from robogpt_replan.backends import STRATEGIES, EmbeddingMatcher, LLMStrategy
from robogpt_replan.inprocess import InProcessReplanClient
from robogpt_replan.main import build_service, create_app
from robogpt_replan.service import ReplanService
from robogpt_replan.settings import ReplanSettings

REQUEST = ReplanRequest(target="CoffeeTable", candidates=[Candidate(object_type="SideTable", pixels=800),
                                                          Candidate(object_type="Sofa")])


def test_the_registry_holds_both_strategies_and_the_settings_pick_the_default():
    assert STRATEGIES.names() == [s.value for s in ReplanStrategy] == ["embedding", "llm"]
    plain = build_service(ReplanSettings())
    assert isinstance(plain.matcher, EmbeddingMatcher) and plain.llm is None
    assert plain.strategy is ReplanStrategy.EMBEDDING
    with_llm = build_service(ReplanSettings(strategy="llm", llm_base_url="http://127.0.0.1:9/v1", llm_model="m"))
    assert isinstance(with_llm.llm, LLMStrategy) and with_llm.llm.matcher is with_llm.matcher
    assert with_llm.strategy is ReplanStrategy.LLM and with_llm.backends().active == "llm"
    asyncio.run(with_llm.aclose())
    plain.matcher.embedder.close()
    partial = Registry("replan")  # a registry without the llm strategy cannot default to it
    partial.register("embedding", STRATEGIES.entry("embedding").target)
    with pytest.raises(UnknownBackendName):
        build_service(ReplanSettings(strategy="llm"), partial)


def test_get_backends_lists_both_strategies_and_the_default(client):
    r = client.get("/backends")
    assert r.status_code == 200, r.text
    body = BackendListResponse.model_validate(r.json())
    assert body.active == "embedding"
    assert [(b.name, b.installed, b.reason) for b in body.backends] == [("embedding", True, None), ("llm", True, None)]


def test_an_uninstalled_strategy_is_listed_with_the_reason(service, monkeypatch):
    registry = copy.deepcopy(STRATEGIES)
    registry.register("ghost", "no_such_module_xyz.strategy:create", requires=("no_such_module_xyz",))
    monkeypatch.setattr(service_module, "STRATEGIES", registry)
    app = create_app(ReplanSettings())
    with TestClient(app) as c:
        body = c.get("/backends").json()
    ghost = next(b for b in body["backends"] if b["name"] == "ghost")
    assert ghost["installed"] is False and ghost["reason"] == "not installed: no_such_module_xyz"


async def test_warmup_calls_the_services_warmup_once():
    calls = []

    class Counting(ReplanService):
        async def warmup(self) -> None:
            calls.append(1)
            await asyncio.sleep(0.01)
            self.matcher._ready = True

    base = build_service(ReplanSettings())
    svc = Counting(base.matcher, threshold=0.75)
    client = InProcessReplanClient(svc)
    assert not await client.ready()
    await asyncio.gather(client.warmup(), client.warmup())
    await client.warmup()
    assert calls == [1] and await client.ready()
    assert not hasattr(svc, "_warm")  # no flag set on the service
    await client.aclose()  # not its service: left open
    assert not svc.matcher.embedder._executor._shutdown


async def test_a_warm_service_is_not_warmed_again(service):
    client = InProcessReplanClient(service)  # the session's service: already warm
    calls = []
    original = service.warmup
    service.warmup = lambda: calls.append(1) or original()  # type: ignore[method-assign]
    try:
        await client.warmup()
    finally:
        del service.warmup
    assert calls == [] and await client.ready()


async def test_default_settings_are_one_torch_thread_and_the_client_owns_the_service(service):
    client = InProcessReplanClient()
    assert client._service.matcher.embedder.threads == 1
    await client.warmup()
    assert await client.ready()
    await client.aclose()
    assert client._service.matcher.embedder._executor._shutdown


async def test_in_process_and_http_clients_are_replan_ports_and_answer_alike(service):
    app = create_app(ReplanSettings())
    async with app.router.lifespan_context(app):
        http = ReplanClient("http://replan", transport=httpx.ASGITransport(app=app))
        inproc = InProcessReplanClient(service)
        answers = []
        for client in (inproc, http):
            assert isinstance(client, ReplanPort)
            await client.warmup()
            for _ in range(200):
                if await client.ready():
                    break
                await asyncio.sleep(0.05)
            assert await client.ready()
            answer = await client.replan(REQUEST)
            answers.append((answer.model_copy(update={"latency_ms": 0.0}), await client.backends()))
            await client.aclose()
    assert answers[0] == answers[1] and answers[0][0].replacement == "SideTable"
    public = {m for m in dir(InProcessReplanClient) if not m.startswith("_")}
    assert set(dir(ReplanClient)) >= public
