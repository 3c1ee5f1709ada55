"""The service over a real Redis: inventory, the threshold p, dynamic update, concurrent replicas."""

import asyncio
import uuid

import pytest
from redis.asyncio import Redis
from robogpt_perception.backends import build_backend
from robogpt_perception.service import PerceptionService
from robogpt_perception.settings import PerceptionSettings
from robogpt_perception.store import RedisMapStore
from robogpt_perception.synthetic import Box, frame_payload
from robogpt_shared import geometry as g
from robogpt_shared.contracts.perception import (
    CreateMapRequest,
    FrameRequest,
    MapExists,
    PoseOffMap,
    UnknownEpisode,
    UnknownObjectType,
)

TABLE = Box(3, "DiningTable", (-1.0, 0.0, 1.4), (0.0, 0.7, 2.2))
APPLE = Box(4, "Apple", (-0.6, 0.7, 1.7), (-0.5, 0.8, 1.8))
POSE = g.Pose(x=0.0, z=0.0, horizon=30)


@pytest.fixture
async def make_service(redis_url):
    prefix = f"test:{uuid.uuid4().hex}:"
    clients = []

    def make(**overrides):
        settings = PerceptionSettings(redis_url=redis_url, key_prefix=prefix, **overrides)
        redis = Redis.from_url(redis_url)
        clients.append(redis)
        store = RedisMapStore(redis, prefix=settings.key_prefix, ttl_s=settings.map_ttl_s)
        return PerceptionService(settings, store, build_backend("gt"))

    yield make
    for redis in clients:
        await redis.aclose()


def frame(pose, boxes, step):
    return FrameRequest.model_validate(frame_payload(pose, boxes, step))


async def test_channels_cover_large_objects_and_the_goal_family(make_service):
    svc = make_service()
    created = await svc.create_map("ep1", CreateMapRequest(targets=["glassbottle"], scene="FloorPlan1"))
    assert created.created and created.channels[:2] == ["obstacle", "explored"]
    assert {"Fridge", "CounterTop", "Glassbottle", "WineBottle", "SoapBottle", "SprayBottle"} <= set(created.channels)
    assert "Apple" not in created.channels and "Bed" not in created.channels  # Bed is not in a kitchen
    again = await svc.create_map("ep1", CreateMapRequest(targets=["Glassbottle"], scene="FloorPlan1"))
    assert not again.created and again.channels == created.channels
    with pytest.raises(MapExists):
        await svc.create_map("ep1", CreateMapRequest(targets=["Apple"]))
    with pytest.raises(UnknownObjectType):
        await svc.create_map("ep2", CreateMapRequest(targets=["Unicorn"]))


async def test_threshold_p_gates_confirmed(make_service):
    svc = make_service(confirm_pixels=400)
    await svc.create_map("ep", CreateMapRequest(targets=["Apple"]))
    far = await svc.process_frame("ep", frame(POSE, [TABLE, APPLE], 0))
    apple = next(o for o in far.objects if o.object_type == "Apple")
    assert 0 < apple.pixels < 400 and apple.mapped
    assert "Apple" in far.inventory and "Apple" not in far.confirmed
    assert "DiningTable" in far.confirmed and "Floor" not in far.inventory
    near = await svc.process_frame("ep", frame(g.Pose(x=-0.55, z=1.1, horizon=45), [TABLE, APPLE], 1))
    assert next(o for o in near.objects if o.object_type == "Apple").pixels >= 400
    assert "Apple" in near.confirmed
    assert near.version == far.version + 1


async def test_a_target_gone_from_its_place_leaves_map_and_inventory(make_service):
    svc = make_service(confirm_pixels=10)
    await svc.create_map("ep", CreateMapRequest(targets=["Apple"]))
    first = await svc.process_frame("ep", frame(POSE, [TABLE, APPLE], 0))
    assert "Apple" in first.confirmed
    second = await svc.process_frame("ep", frame(POSE, [TABLE], 1))
    assert second.cleared == ["Apple"]
    assert "Apple" not in second.inventory and "DiningTable" in second.inventory
    state = await svc.get_map("ep")
    assert [o.object_type for o in state.objects] == ["DiningTable"]
    assert state.frames == 2 and len(state.path) == 2


async def test_unmapped_small_objects_still_enter_the_inventory(make_service):
    svc = make_service(confirm_pixels=10)
    await svc.create_map("ep", CreateMapRequest(targets=["Mug"]))  # Apple gets no channel
    response = await svc.process_frame("ep", frame(POSE, [TABLE, APPLE], 0))
    apple = next(o for o in response.objects if o.object_type == "Apple")
    assert not apple.mapped and "Apple" in response.confirmed


async def test_unknown_episode_and_pose_off_the_map(make_service):
    svc = make_service(map_size=100)  # 5 m x 5 m around the first pose
    with pytest.raises(UnknownEpisode):
        await svc.process_frame("nope", frame(POSE, [TABLE], 0))
    await svc.create_map("ep", CreateMapRequest())
    await svc.process_frame("ep", frame(POSE, [TABLE], 0))
    before = await svc.get_map("ep")
    with pytest.raises(PoseOffMap):
        await svc.process_frame("ep", frame(g.Pose(x=3.0, z=0.0), [TABLE], 1))
    after = await svc.get_map("ep")
    assert after.version == before.version and after.grid == before.grid and after.frames == 1


async def test_two_replicas_updating_one_episode_never_lose_a_frame(make_service):
    a, b = make_service(), make_service()  # separate Redis connections: two replicas
    await a.create_map("ep", CreateMapRequest(targets=["Apple"]))
    poses = [g.Pose(x=0.25 * (i % 4), z=-0.25 * (i // 4), rotation=90 * (i % 4), horizon=30) for i in range(12)]
    frames = [frame(p, [TABLE, APPLE], i) for i, p in enumerate(poses)]
    results = await asyncio.gather(*((a if i % 2 else b).process_frame("ep", f) for i, f in enumerate(frames)))
    state = await a.get_map("ep")
    assert state.frames == 12 and len(state.path) == 12
    assert sorted(r.version for r in results) == list(range(1, 13))
    assert sorted(state.path) == sorted((p.x, p.z) for p in poses)
