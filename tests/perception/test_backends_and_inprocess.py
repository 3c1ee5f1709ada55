"""The perception backend registry, `GET /backends`, the one lifecycle name (`warmup`), and the
in-process client next to the typed HTTP client: both are PerceptionPorts and answer alike."""

import copy
import uuid

import httpx
import pytest
from fastapi.testclient import TestClient
from pydantic import ValidationError
from robogpt_perception import service as service_module
from robogpt_perception.backends import PERCEPTION_BACKENDS, PerceptionBackend, build_backend
from robogpt_perception.backends.gt import GroundTruthBackend
from robogpt_perception.inprocess import IN_PROCESS_MAP_TTL_S, InProcessPerceptionClient
from robogpt_perception.main import create_app
from robogpt_perception.settings import PerceptionSettings
from robogpt_perception.synthetic import Box, frame_payload
from robogpt_shared import geometry as g
from robogpt_shared.clients.perception import PerceptionClient
from robogpt_shared.contracts.backends import BackendListResponse
from robogpt_shared.contracts.perception import CreateMapRequest, FrameRequest, UnknownEpisode
from robogpt_shared.kit.registry import BackendMissing, UnknownBackendName
from robogpt_shared.ports import PerceptionPort

TABLE = Box(3, "DiningTable", (-1.0, 0.0, 1.4), (0.0, 0.7, 2.2))
APPLE = Box(4, "Apple", (-0.6, 0.7, 1.7), (-0.5, 0.8, 1.8))


def _settings(redis_url: str, **kw) -> PerceptionSettings:
    return PerceptionSettings(redis_url=redis_url, key_prefix=f"test:{uuid.uuid4().hex}:", **kw)


def test_the_registry_has_the_three_backends_and_what_they_need():
    assert PERCEPTION_BACKENDS.names() == ["gt", "learned", "ultralytics"]
    assert PERCEPTION_BACKENDS.entry("gt").requires == ()
    assert "torch" in PERCEPTION_BACKENDS.entry("learned").requires
    assert "torch" in PERCEPTION_BACKENDS.entry("ultralytics").requires
    assert isinstance(build_backend("gt"), GroundTruthBackend)
    with pytest.raises(ValueError, match="unknown perception backend 'nope'") as info:
        build_backend("nope")
    assert isinstance(info.value, UnknownBackendName)


def test_every_backend_has_the_one_lifecycle_name():
    from robogpt_perception.backends.learned import LearnedBackend  # neither imports torch until warmup
    from robogpt_perception.backends.ultralytics import UltralyticsBackend

    assert GroundTruthBackend().warmup() is None  # the base's no-op: no caller needs hasattr
    for cls in (GroundTruthBackend, LearnedBackend, UltralyticsBackend):
        assert PerceptionBackend in cls.__mro__ and callable(cls.warmup) and not hasattr(cls, "warm_up")


def test_get_backends_lists_each_backend_and_the_active_one(redis_url):
    with TestClient(create_app(_settings(redis_url))) as client:
        r = client.get("/backends")
    assert r.status_code == 200, r.text
    body = BackendListResponse.model_validate(r.json())
    assert body.active == "gt"
    by_name = {b.name: b for b in body.backends}
    assert list(by_name) == ["gt", "learned", "ultralytics"]
    assert by_name["gt"].installed and by_name["gt"].reason is None
    for name in ("learned", "ultralytics"):
        missing = PERCEPTION_BACKENDS.entry(name).missing()
        assert by_name[name].installed == (not missing)
        assert (by_name[name].reason is None) == (not missing)


def test_an_uninstalled_backend_is_listed_with_the_reason(redis_url, monkeypatch):
    registry = copy.deepcopy(PERCEPTION_BACKENDS)
    registry.register("ghost", "no_such_module_xyz.backend:create", requires=("no_such_module_xyz",))
    monkeypatch.setattr(service_module, "PERCEPTION_BACKENDS", registry)
    with TestClient(create_app(_settings(redis_url))) as client:
        body = client.get("/backends").json()
    ghost = next(b for b in body["backends"] if b["name"] == "ghost")
    assert ghost["installed"] is False and ghost["reason"] == "not installed: no_such_module_xyz"
    with pytest.raises(BackendMissing, match="no_such_module_xyz"):
        build_backend("ghost", registry=registry)


class _CountingBackend(GroundTruthBackend):
    def __init__(self) -> None:
        self.warmups = 0

    def warmup(self) -> None:
        self.warmups += 1


async def test_the_in_process_client_is_built_like_the_agents_stack(redis_url):
    settings = _settings(redis_url)
    async with InProcessPerceptionClient(settings=settings) as client:
        service = client._service
        redis, closed = service.store.redis, []
        close = redis.aclose
        redis.aclose = lambda: (closed.append(True), close())[1]
        assert isinstance(service.backend, GroundTruthBackend) and service.settings is settings
        assert service.store.prefix == settings.key_prefix
        assert service.store.ttl_ms == IN_PROCESS_MAP_TTL_S * 1000 == 3600 * 1000
        assert not await client.ready()  # not warmed up yet
        await client.warmup()
        assert await client.ready()
        assert (await client.backends()).active == "gt"
    assert closed == [True]  # the connection it opened is closed, once
    await client.aclose()
    assert closed == [True]


async def test_warmup_warms_the_backend_once(redis_url):
    from redis.asyncio import Redis

    from robogpt_perception.service import PerceptionService
    from robogpt_perception.store import RedisMapStore

    settings = _settings(redis_url)
    redis = Redis.from_url(redis_url)
    backend = _CountingBackend()
    service = PerceptionService(settings, RedisMapStore(redis, prefix=settings.key_prefix, ttl_s=60), backend)
    client = InProcessPerceptionClient(service)
    for _ in range(3):
        await client.warmup()
    assert backend.warmups == 1
    await client.aclose()  # the caller's Redis stays open
    await service.store.ping()
    await redis.aclose()


async def test_create_map_validates_the_request_again(redis_url):
    async with InProcessPerceptionClient(settings=_settings(redis_url)) as client:
        with pytest.raises(ValidationError):
            await client.create_map("ep", CreateMapRequest.model_construct(targets=[], candidates=[], scene=None,
                                                                           confirm_pixels=0, origin=None))


async def test_in_process_and_http_clients_are_perception_ports_and_answer_alike(redis_url):
    app = create_app(_settings(redis_url))
    frames = [FrameRequest.model_validate(frame_payload(g.Pose(x=0.25 * i, z=0, horizon=30), [TABLE, APPLE], i))
              for i in range(2)]
    answers = []
    async with app.router.lifespan_context(app):
        http = PerceptionClient("http://perception", transport=httpx.ASGITransport(app=app))
        inproc = InProcessPerceptionClient(settings=_settings(redis_url))
        for client in (inproc, http):
            assert isinstance(client, PerceptionPort)
            await client.warmup()
            assert await client.ready()
            created = await client.create_map("ep", CreateMapRequest(targets=["Apple"]))
            posted = [await client.post_frame("ep", f) for f in frames]
            state = await client.get_map("ep")
            png = await client.map_png("ep")
            deleted = await client.delete_map("ep")
            with pytest.raises(UnknownEpisode):
                await client.get_map("ep")
            answers.append((created, posted, state, png[:8], deleted, await client.backends()))
            await client.aclose()
    assert answers[0] == answers[1]
    public = {m for m in dir(InProcessPerceptionClient) if not m.startswith("_")}
    assert set(dir(PerceptionClient)) >= public
